#include "derivlab/security/security.h"

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include "derivlab/dds/security_files.h"
#include "derivlab/process/child.h"
#include "derivlab/process/environment.h"

#ifndef DERIVLAB_DDS_SECURITY_PLUGIN_DIR
#define DERIVLAB_DDS_SECURITY_PLUGIN_DIR "/usr/lib/x86_64-linux-gnu/libddsc0debian"
#endif

namespace derivlab::security {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

// Every service also writes its health, timing figures and lab events (service::EventWriter).
const std::vector<std::string> kServiceTopics = {"derivlab/health", "derivlab/timing", "derivlab/lab_event"};

std::vector<std::string> With(std::vector<std::string> own) {
  own.insert(own.end(), kServiceTopics.begin(), kServiceTopics.end());
  return own;
}

std::string Utc(Clock::time_point t) { return dds::FormatPermissionsTime(t); }

constexpr const char* kDomains = "<domains><id_range><min>0</min><max>230</max></id_range></domains>";

void WriteFile(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(file.string() + ": cannot be written");
}

// Runs openssl with `args`; on failure throws with the command line and its output.
void Openssl(const std::string& openssl, const std::vector<std::string>& args, const fs::path& log) {
  process::ProcessSpec spec;
  spec.name = "openssl";
  spec.executable = openssl;
  if (openssl.find('/') == std::string::npos) {
    // ChildProcess wants a path: look it up in PATH.
    spec.executable.clear();
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path ? path : "/usr/bin:/bin");
    for (std::string d; std::getline(dirs, d, ':');) {
      const fs::path candidate = fs::path(d.empty() ? "." : d) / openssl;
      if (access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate)) {
        spec.executable = candidate.string();
        break;
      }
    }
    if (spec.executable.empty()) {
      throw std::runtime_error(openssl + ": not found in PATH (install Debian's openssl package)");
    }
  }
  spec.args = args;
  std::string line = spec.executable;
  for (const auto& a : args) line += " " + a;
  process::ChildProcess child(spec, log);
  const process::ProcessResult r = child.Wait(120.0);
  if (r.failed || r.exit_code != 0) {
    std::string tail;
    for (const auto& l : child.TailLog(8)) tail += "\n  " + l;
    throw std::runtime_error("`" + line + "` failed (" + r.Describe() + "):" + tail);
  }
}

void SignDocument(const std::string& openssl, const fs::path& dir, const fs::path& xml, const fs::path& p7s) {
  Openssl(openssl,
          {"smime", "-sign", "-in", xml.string(), "-text", "-out", p7s.string(), "-signer",
           (dir / "ca" / "permissions_ca.pem").string(), "-inkey",
           (dir / "ca" / "permissions_ca_key.pem").string()},
          dir / "ca" / "openssl.log");
}

void MakeCa(const std::string& openssl, const fs::path& dir, const std::string& name,
            const std::string& cn, const std::string& days) {
  Openssl(openssl,
          {"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
           "-keyout", (dir / "ca" / (name + "_key.pem")).string(), "-out",
           (dir / "ca" / (name + ".pem")).string(), "-days", days, "-subj", "/O=derivlab/CN=" + cn},
          dir / "ca" / "openssl.log");
}

}  // namespace

const std::vector<Role>& Roles() {
  static const std::vector<Role> roles = {
      {"plant", "derivlab-plant: measurements and ground truth",
       With({"derivlab/measurement", "derivlab/ground_truth"})},
      {"estimator", "derivlab-estimator: estimates and replies to estimator control",
       With({"derivlab/estimate", "derivlab/estimate_batch", "derivlab/estimator_control_reply"})},
      {"monitor", "derivlab-monitor: variant summaries", With({"derivlab/variant_summary"})},
      // One identity per process: Cyclone DDS 0.10's access control plugin holds one local
      // permissions document per domain, so a second participant of the operator's identity in
      // the monitor would still have the monitor's rights.
      {"dashboard", "derivlab-monitor serving the live dashboard (lab up --dashboard): variant "
                    "summaries and the page's estimator control",
       With({"derivlab/variant_summary", "derivlab/estimator_control"})},
      {"diagnosis", "derivlab-diagnosis: fault reports", With({"derivlab/fault_report"})},
      {"controller", "derivlab-controller: control commands", With({"derivlab/control_command"})},
      {"recorder", "derivlab-recorder: reads everything", With({})},
      {"launcher", "derivlab lab up / scenario: lab events", With({})},
      {"health", "derivlab-health: reads health", With({})},
      {"operator", "an operator: estimator control (lab set-variant, add-variant, remove)",
       With({"derivlab/estimator_control"})},
      {"observer", "reads every derivlab/* topic, writes nothing", {}},
  };
  return roles;
}

std::string RoleOfExecutable(std::string_view executable) {
  const std::string name = fs::path(std::string(executable)).filename().string();
  if (name == "derivlab") return "launcher";
  constexpr std::string_view prefix = "derivlab-";
  if (name.rfind(prefix, 0) != 0) return "";
  const std::string role = name.substr(prefix.size());
  for (const Role& r : Roles()) {
    if (r.name == role) return role;
  }
  return "";
}

std::string IdentityOfProcess(std::string_view executable, bool dashboard) {
  const std::string role = RoleOfExecutable(executable);
  return dashboard && role == "monitor" ? std::string("dashboard") : role;
}

std::string GovernanceXml() {
  std::ostringstream x;
  auto rule = [&](const std::string& topics, const char* meta, const char* data) {
    x << "        <topic_rule>\n"
      << "          <topic_expression>" << topics << "</topic_expression>\n"
      << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      << "          <enable_read_access_control>true</enable_read_access_control>\n"
      << "          <enable_write_access_control>true</enable_write_access_control>\n"
      << "          <metadata_protection_kind>" << meta << "</metadata_protection_kind>\n"
      << "          <data_protection_kind>" << data << "</data_protection_kind>\n"
      << "        </topic_rule>\n";
  };
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- derivlab's DDS Security governance (derivlab security init): only authenticated\n"
    << "     participants join; every derivlab/* topic is access-controlled; the control topics\n"
    << "     are signed and encrypted, the sensor and estimate streams are authenticated in clear. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
    << "  <domain_access_rules>\n    <domain_rule>\n      " << kDomains << "\n"
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n";
  rule("derivlab/estimator_control*", "SIGN", "ENCRYPT");
  rule("derivlab/control_command", "SIGN", "ENCRYPT");
  rule("*", "NONE", "NONE");
  x << "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x.str();
}

std::string PermissionsXml(const std::string& identity, const Role& role, Clock::time_point from,
                           Clock::time_point until) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- " << identity << ": " << role.description << " (derivlab security init) -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n    <grant name=\"" << identity << "\">\n"
    << "      <subject_name>CN=" << identity << ",O=derivlab</subject_name>\n"
    << "      <validity>\n        <not_before>" << Utc(from) << "</not_before>\n"
    << "        <not_after>" << Utc(until) << "</not_after>\n      </validity>\n";
  if (!role.publish.empty() || role.subscribe) {
    x << "      <allow_rule>\n        " << kDomains << "\n";
    if (!role.publish.empty()) {
      x << "        <publish>\n          <topics>\n";
      for (const auto& t : role.publish) x << "            <topic>" << t << "</topic>\n";
      x << "          </topics>\n        </publish>\n";
    }
    if (role.subscribe) {
      x << "        <subscribe>\n          <topics>\n            <topic>derivlab/*</topic>\n"
        << "          </topics>\n        </subscribe>\n";
    }
    x << "      </allow_rule>\n";
  }
  x << "      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return x.str();
}

std::string CycloneProfile(const std::string& plugin_dir) {
  const std::string lib = "${DERIVLAB_DDS_SECURITY_PLUGINS:-" +
                          (plugin_dir.empty() ? std::string(DERIVLAB_DDS_SECURITY_PLUGIN_DIR) : plugin_dir) + "}";
  const std::string id = "${DERIVLAB_SECURITY_IDENTITY}";
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!--\n  derivlab's DDS Security profile (Cyclone DDS built-in plugins), a fragment added after the\n"
    << "  network profile: CYCLONEDDS_URI=file://.../loopback.xml,file://.../lab-secure.xml. Every\n"
    << "  file comes from DERIVLAB_SECURITY_IDENTITY=DIR/<identity> (derivlab security init DIR);\n"
    << "  DERIVLAB_DDS_SECURITY_PLUGINS overrides the plugins' folder. It never runs alone and pins\n"
    << "  no interface: on the development and CI machines it follows loopback.xml, which pins lo;\n"
    << "  after lab-network.xml it is the real lab's security profile.\n-->\n"
    << "<CycloneDDS xmlns=\"https://cdds.io/config\">\n  <Domain id=\"any\">\n    <Security>\n"
    << "      <Authentication>\n"
    << "        <Library path=\"" << lib << "/libdds_security_auth.so\" initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>\n"
    << "        <IdentityCA>file:" << id << "/../ca/identity_ca.pem</IdentityCA>\n"
    << "        <IdentityCertificate>file:" << id << "/cert.pem</IdentityCertificate>\n"
    << "        <PrivateKey>file:" << id << "/key.pem</PrivateKey>\n"
    << "      </Authentication>\n      <AccessControl>\n"
    << "        <Library path=\"" << lib << "/libdds_security_ac.so\" initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>\n"
    << "        <PermissionsCA>file:" << id << "/../ca/permissions_ca.pem</PermissionsCA>\n"
    << "        <Governance>file:" << id << "/../governance.p7s</Governance>\n"
    << "        <Permissions>file:" << id << "/permissions.p7s</Permissions>\n"
    << "      </AccessControl>\n      <Cryptographic>\n"
    << "        <Library path=\"" << lib << "/libdds_security_crypto.so\" initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/>\n"
    << "      </Cryptographic>\n    </Security>\n  </Domain>\n</CycloneDDS>\n";
  return x.str();
}

void Init(const InitOptions& o, std::ostream& log) {
  if (o.dir.empty()) throw std::runtime_error("security init: no folder given");
  if (fs::exists(o.dir) && !fs::is_empty(o.dir) && !o.force) {
    throw std::runtime_error(o.dir.string() + ": exists and is not empty (--force overwrites its files)");
  }
  if (!(o.valid_days > 0.0) || !(o.valid_days <= 36500.0)) {
    std::ostringstream shown;
    shown << o.valid_days;
    throw std::runtime_error("security init: --days " + shown.str() +
                             " is not a number of days in (0, 36500]");
  }
  // Every name is checked before the first file is written: a refused --operator leaves no
  // half-made folder behind.
  std::vector<std::pair<std::string, const Role*>> identities;
  for (const Role& r : Roles()) identities.emplace_back(r.name, &r);
  const Role* op = nullptr;
  for (const Role& r : Roles()) if (r.name == "operator") op = &r;
  for (const auto& name : o.operators) {
    if (name.empty() || name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos) {
      throw std::runtime_error("security init: --operator \"" + name + "\": use lower-case letters, digits, - and _");
    }
    for (const auto& [taken, role] : identities) {
      if (taken == name) {
        throw std::runtime_error("security init: --operator \"" + name + "\" is " +
                                 (role == op && name != "operator" ? "given twice" : "a role's identity already"));
      }
    }
    if (name == "ca") throw std::runtime_error("security init: --operator \"ca\" is the CAs' folder");
    identities.emplace_back(name, op);
  }
  const fs::path dir = fs::absolute(o.dir).lexically_normal();
  fs::create_directories(dir / "ca");
  const std::string days = std::to_string(static_cast<long>(std::ceil(o.valid_days)));
  MakeCa(o.openssl, dir, "identity_ca", "derivlab identity CA", days);
  MakeCa(o.openssl, dir, "permissions_ca", "derivlab permissions CA", days);
  log << "CAs:         " << (dir / "ca").string() << " (identity_ca.pem, permissions_ca.pem; keep the *_key.pem private)\n";

  WriteFile(dir / "governance.xml", GovernanceXml());
  SignDocument(o.openssl, dir, dir / "governance.xml", dir / "governance.p7s");
  log << "governance:  " << (dir / "governance.p7s").string() << '\n';

  // Permissions start an hour back, so that clocks a little apart accept them at once.
  const Clock::time_point from = Clock::now() - std::chrono::hours(1);
  const Clock::time_point until =
      Clock::now() + std::chrono::seconds(static_cast<long long>(o.valid_days * 86400.0));
  for (const auto& [name, role] : identities) {
    const fs::path id = dir / name;
    fs::create_directories(id);
    Openssl(o.openssl,
            {"req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-keyout",
             (id / "key.pem").string(), "-out", (id / "cert.csr").string(), "-subj", "/O=derivlab/CN=" + name},
            dir / "ca" / "openssl.log");
    Openssl(o.openssl,
            {"x509", "-req", "-in", (id / "cert.csr").string(), "-CA", (dir / "ca" / "identity_ca.pem").string(),
             "-CAkey", (dir / "ca" / "identity_ca_key.pem").string(), "-CAcreateserial", "-out",
             (id / "cert.pem").string(), "-days", days},
            dir / "ca" / "openssl.log");
    fs::remove(id / "cert.csr");
    WriteFile(id / "permissions.xml", PermissionsXml(name, *role, from, until));
    SignDocument(o.openssl, dir, id / "permissions.xml", id / "permissions.p7s");
    log << "identity:    " << name << std::string(name.size() < 11 ? 11 - name.size() : 1, ' ') << role->description << '\n';
  }
  WriteFile(dir / "cyclonedds-secure.xml", CycloneProfile());
  log << "profile:     " << (dir / "cyclonedds-secure.xml").string() << '\n'
      << "valid until: " << Utc(until) << " UTC\n";
}

std::vector<fs::path> Sign(const fs::path& dir_in, const std::string& openssl) {
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  if (!fs::exists(dir / "ca" / "permissions_ca_key.pem")) {
    throw std::runtime_error((dir / "ca" / "permissions_ca_key.pem").string() +
                             ": missing (is " + dir.string() + " a folder of derivlab security init?)");
  }
  std::vector<fs::path> written;
  if (fs::exists(dir / "governance.xml")) {
    SignDocument(openssl, dir, dir / "governance.xml", dir / "governance.p7s");
    written.push_back(dir / "governance.p7s");
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::exists(e.path() / "permissions.xml")) {
      SignDocument(openssl, dir, e.path() / "permissions.xml", e.path() / "permissions.p7s");
      written.push_back(e.path() / "permissions.p7s");
    }
  }
  return written;
}

std::vector<std::string> EnvironmentFor(const fs::path& dir_in, const std::string& identity,
                                        const std::string& base_uri) {
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  const std::string profile = "file://" + (dir / "cyclonedds-secure.xml").string();
  return {std::string(dds::kSecurityIdentityEnv) + "=" + (dir / identity).string(),
          "CYCLONEDDS_URI=" + (base_uri.empty() ? profile : base_uri + "," + profile)};
}

void UseIdentity(const fs::path& dir, const std::string& identity) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  std::string base = (uri != nullptr && *uri != '\0') ? uri : process::DefaultDdsUri();
  for (const std::string& kv : EnvironmentFor(dir, identity, base)) {
    const auto eq = kv.find('=');
    setenv(kv.substr(0, eq).c_str(), kv.substr(eq + 1).c_str(), 1);
  }
}

}  // namespace derivlab::security
