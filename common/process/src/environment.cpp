#include "derivlab/process/environment.h"

#include <cerrno>
#include <cstdlib>
#include <map>
#include <stdexcept>

extern char** environ;

namespace derivlab::process {

namespace fs = std::filesystem;

std::uint32_t DomainFromEnv() {
  const char* text = std::getenv("DERIVLAB_DOMAIN");
  if (text == nullptr || *text == '\0') return 0;
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text, &end, 10);
  if (errno != 0 || *end != '\0' || value < 0 || value > 232) {
    throw std::invalid_argument(std::string("DERIVLAB_DOMAIN: value \"") + text +
                                "\" is not a domain id 0..232");
  }
  return static_cast<std::uint32_t>(value);
}

fs::path SelfDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

std::string FindLoopbackDdsUri(const fs::path& from) {
  for (fs::path dir = from; !dir.empty(); dir = dir.parent_path()) {
    const fs::path p = dir / "deploy/cyclonedds/loopback.xml";
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return "file://" + p.string();
    if (dir == dir.root_path()) break;
  }
  return "";
}

std::string DefaultDdsUri() {
  const std::string found = FindLoopbackDdsUri(SelfDir());
  if (!found.empty()) return found;
#ifdef DERIVLAB_DEFAULT_DDS_URI
  return DERIVLAB_DEFAULT_DDS_URI;
#else
  return "";
#endif
}

void EnsureLoopbackDds() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return;
  const std::string def = DefaultDdsUri();
  if (!def.empty()) setenv("CYCLONEDDS_URI", def.c_str(), 1);
}

std::vector<std::string> ChildEnvironment(const std::vector<std::string>& extra,
                                          const std::string& default_dds_uri, const std::string& out_dir) {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e; ++e) {
    std::string kv(*e);
    const auto eq = kv.find('=');
    if (eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  if (env["CYCLONEDDS_URI"].empty()) {
    if (!default_dds_uri.empty()) env["CYCLONEDDS_URI"] = default_dds_uri;
    else env.erase("CYCLONEDDS_URI");
  }
  if (!out_dir.empty()) env["DERIVLAB_OUT"] = out_dir;
  for (const auto& kv : extra) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  std::vector<std::string> out;
  out.reserve(env.size());
  for (const auto& [k, v] : env) out.push_back(k + "=" + v);
  return out;
}

}  // namespace derivlab::process
