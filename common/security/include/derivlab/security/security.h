#pragma once
/// @file
/// DDS Security for the lab with Cyclone DDS's built-in plugins (authentication, access control,
/// cryptography): the identities of the lab's services and operators, what each may publish,
/// the governance and permissions documents, their signing with openssl, and the Cyclone
/// profile that switches security on for a process.
///
/// `derivlab security init DIR` lays out (see derivlab/dds/security_files.h):
///
///     DIR/ca/identity_ca.pem, identity_ca_key.pem     signs the identities' certificates
///     DIR/ca/permissions_ca.pem, permissions_ca_key.pem  signs governance and permissions
///     DIR/governance.xml, governance.p7s               the domain's rules
///     DIR/<identity>/cert.pem, key.pem, permissions.xml, permissions.p7s
///     DIR/cyclonedds-secure.xml                        the Cyclone profile fragment
///
/// A process runs with an identity when DERIVLAB_SECURITY_IDENTITY=DIR/<identity> and
/// CYCLONEDDS_URI ends with file://DIR/cyclonedds-secure.xml (EnvironmentFor()).

#include <chrono>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace derivlab::security {

/// What one kind of participant may do: every authenticated identity may subscribe to every
/// derivlab/* topic; writing is allowed per role.
struct Role {
  std::string name;                  ///< identity name, e.g. "plant"
  std::string description;           ///< one line for `security init`'s listing
  std::vector<std::string> publish;  ///< topics (or patterns) it may write
  bool subscribe = true;             ///< may read derivlab/*
};

/// The lab's roles: plant, estimator, monitor, dashboard (the monitor serving the live
/// dashboard: the monitor's topics and estimator control, for the page's requests), diagnosis,
/// controller, recorder, launcher (lab up, scenario), health (derivlab-health), operator (lab
/// set-variant etc.), observer (reads only). Only operator and dashboard write estimator control.
const std::vector<Role>& Roles();

/// The role of a lab executable by its file name ("derivlab-plant" -> "plant"; "derivlab" ->
/// "launcher"); "" when it is none of the lab's.
std::string RoleOfExecutable(std::string_view executable);

/// The identity a lab process runs with under `lab up --security`: its role (RoleOfExecutable),
/// except the monitor when it serves the dashboard (`dashboard`), which runs as "dashboard".
std::string IdentityOfProcess(std::string_view executable, bool dashboard);

/// The governance document: domains 0..230 (the most Cyclone DDS 0.10 parses in a governance), no unauthenticated participants, join access
/// control, discovery and liveliness encrypted, read and write access control on every
/// derivlab/* topic, the control topics (estimator control and its replies, control commands)
/// signed and encrypted, the streams in clear (authenticated, access-controlled).
std::string GovernanceXml();

/// The permissions of `identity` with `role`'s rules, valid from `from` to `until` (UTC), for
/// the certificate subject "CN=<identity>,O=derivlab".
std::string PermissionsXml(const std::string& identity, const Role& role,
                           std::chrono::system_clock::time_point from,
                           std::chrono::system_clock::time_point until);

/// The Cyclone DDS profile fragment (Domain/Security) that takes every file from
/// ${DERIVLAB_SECURITY_IDENTITY}: the plugins from `plugin_dir` (default: where this build
/// found Debian's libdds_security_*.so).
std::string CycloneProfile(const std::string& plugin_dir = "");

/// Options of `derivlab security init`.
struct InitOptions {
  std::filesystem::path dir;
  double valid_days = 365.0;            ///< certificates and permissions
  std::vector<std::string> operators;   ///< extra operator identities (besides "operator")
  bool force = false;                   ///< overwrite an existing DIR's files
  std::string openssl = "openssl";      ///< the openssl executable
};

/// Makes both CAs, governance, one identity per role and per extra operator, and the profile,
/// signing with `openssl` (req, x509, smime). Logs one line per file group to `log`. Throws
/// std::runtime_error naming the folder when it exists with files and `force` is false, and
/// naming the openssl command and its output when one fails.
void Init(const InitOptions& options, std::ostream& log);

/// Re-signs DIR/governance.xml and every DIR/<identity>/permissions.xml (after an edit) into
/// their .p7s with the permissions CA. Returns the files written. Throws std::runtime_error.
std::vector<std::filesystem::path> Sign(const std::filesystem::path& dir,
                                        const std::string& openssl = "openssl");

/// The environment entries ("NAME=value") a process needs to run as `identity` of `dir`:
/// DERIVLAB_SECURITY_IDENTITY and CYCLONEDDS_URI = `base_uri` + ",file://DIR/cyclonedds-secure.xml".
std::vector<std::string> EnvironmentFor(const std::filesystem::path& dir, const std::string& identity,
                                        const std::string& base_uri);

/// Sets those variables in this process (before its first DDS participant).
void UseIdentity(const std::filesystem::path& dir, const std::string& identity);

}  // namespace derivlab::security
