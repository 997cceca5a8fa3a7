#pragma once
/// @file
/// The files of one DDS Security identity as `derivlab security init DIR` lays them out, and the
/// checks a process makes before handing them to Cyclone DDS, so that a bad file is named in
/// the error instead of Cyclone's bare "not allowed by security".
///
///     DIR/ca/identity_ca.pem  DIR/ca/permissions_ca.pem  DIR/governance.p7s
///     DIR/cyclonedds-secure.xml  DIR/<identity>/cert.pem key.pem permissions.xml permissions.p7s

#include <chrono>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace derivlab::dds {

/// A security file that cannot be used: `what()` names the file and the reason.
class SecurityFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The environment variable naming the identity folder (DIR/<identity>) of this process.
inline constexpr const char* kSecurityIdentityEnv = "DERIVLAB_SECURITY_IDENTITY";

/// The identity folder from DERIVLAB_SECURITY_IDENTITY, or nullopt when it is unset or empty.
std::optional<std::filesystem::path> SecurityIdentityFromEnv();

/// Checks the identity folder `dir` (DIR/<identity>) and the shared files of DIR: every file
/// exists and is readable; permissions.p7s and governance.p7s are S/MIME-signed documents; the
/// permissions' validity period contains `now`. Throws SecurityFileError naming the file:
/// "DIR/plant/permissions.p7s: expired: valid until 2020-01-01T00:00:00 (UTC)".
void CheckSecurityIdentity(const std::filesystem::path& dir,
                           std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

/// Parses the `<not_before>`/`<not_after>` form of DDS Security permissions
/// (YYYY-MM-DDTHH:MM:SS, UTC, optional trailing Z); nullopt when it is not of that form.
std::optional<std::chrono::system_clock::time_point> ParsePermissionsTime(const std::string& text);
/// `t` in that form (UTC, whole seconds): the inverse of ParsePermissionsTime.
std::string FormatPermissionsTime(std::chrono::system_clock::time_point t);

}  // namespace derivlab::dds
