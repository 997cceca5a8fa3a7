#include "derivlab/dds/security_files.h"

#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>

namespace derivlab::dds {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw SecurityFileError(file.string() + ": " + (fs::exists(file) ? "cannot be read" : "missing") +
                            " (derivlab security init DIR writes it)");
  }
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The text between <tag> and </tag>, trimmed; nullopt when the tag is absent.
std::optional<std::string> Element(const std::string& doc, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const auto b = doc.find(open);
  if (b == std::string::npos) return std::nullopt;
  const auto e = doc.find(close, b + open.size());
  if (e == std::string::npos) return std::nullopt;
  std::string v = doc.substr(b + open.size(), e - b - open.size());
  const auto first = v.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return std::string();
  return v.substr(first, v.find_last_not_of(" \t\r\n") - first + 1);
}

// A document signed by `openssl smime -sign` (detached, text): a multipart/signed MIME message
// with a PKCS#7 signature part.
void CheckSigned(const fs::path& file, const std::string& doc) {
  if (doc.find("multipart/signed") == std::string::npos ||
      doc.find("pkcs7-signature") == std::string::npos) {
    throw SecurityFileError(file.string() +
                            ": not signed: expected an S/MIME document signed by the permissions CA "
                            "(derivlab security sign DIR re-signs it)");
  }
}

}  // namespace

std::optional<fs::path> SecurityIdentityFromEnv() {
  const char* v = std::getenv(kSecurityIdentityEnv);
  if (v == nullptr || *v == '\0') return std::nullopt;
  return fs::path(v);
}

std::string FormatPermissionsTime(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::optional<std::chrono::system_clock::time_point> ParsePermissionsTime(const std::string& text) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return std::nullopt;
  std::string rest;
  in >> rest;
  if (!rest.empty() && rest != "Z") return std::nullopt;
  return std::chrono::system_clock::from_time_t(timegm(&tm));
}

void CheckSecurityIdentity(const fs::path& given, std::chrono::system_clock::time_point now) {
  // DIR/plant/ and DIR/plant are the same identity.
  fs::path dir = given.lexically_normal();
  if (!dir.has_filename()) dir = dir.parent_path();
  if (!fs::is_directory(dir)) {
    throw SecurityFileError(dir.string() + ": no such identity folder (derivlab security init DIR makes "
                                           "DIR/<identity> for every service and operator)");
  }
  const fs::path root = dir.parent_path();
  for (const fs::path& f : {dir / "cert.pem", dir / "key.pem", root / "cyclonedds-secure.xml",
                            root / "ca" / "identity_ca.pem", root / "ca" / "permissions_ca.pem"}) {
    ReadAll(f);
  }
  const fs::path governance = root / "governance.p7s";
  CheckSigned(governance, ReadAll(governance));
  const fs::path permissions = dir / "permissions.p7s";
  const std::string doc = ReadAll(permissions);
  CheckSigned(permissions, doc);
  const auto before = Element(doc, "not_before"), after = Element(doc, "not_after");
  if (!before || !after) {
    throw SecurityFileError(permissions.string() + ": no <validity> with <not_before> and <not_after>");
  }
  const auto from = ParsePermissionsTime(*before), until = ParsePermissionsTime(*after);
  if (!from) throw SecurityFileError(permissions.string() + ": <not_before> \"" + *before + "\" is not YYYY-MM-DDTHH:MM:SS");
  if (!until) throw SecurityFileError(permissions.string() + ": <not_after> \"" + *after + "\" is not YYYY-MM-DDTHH:MM:SS");
  if (now > *until) {
    throw SecurityFileError(permissions.string() + ": expired: valid until " + *after + " (UTC), now " + FormatPermissionsTime(now));
  }
  if (now < *from) {
    throw SecurityFileError(permissions.string() + ": not valid yet: valid from " + *before + " (UTC), now " + FormatPermissionsTime(now));
  }
}

}  // namespace derivlab::dds
