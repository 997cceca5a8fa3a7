#pragma once
/// @file
/// The environment every derivlab process shares: the DDS domain (DERIVLAB_DOMAIN), the
/// loopback Cyclone DDS profile (CYCLONEDDS_URI), and what a child inherits.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace derivlab::process {

/// The DDS domain id from the environment variable DERIVLAB_DOMAIN (unset or empty: 0).
/// Throws std::invalid_argument naming the variable and its value:
/// `DERIVLAB_DOMAIN: value "x" is not a domain id 0..232`.
std::uint32_t DomainFromEnv();

/// The folder of the running executable (/proc/self/exe), e.g. build/bin; the current folder
/// when /proc is not readable.
std::filesystem::path SelfDir();

/// The loopback Cyclone DDS profile of this checkout: deploy/cyclonedds/loopback.xml in a
/// folder above `from` (build/bin -> repo) as a file:// URI; "" when there is none.
std::string FindLoopbackDdsUri(const std::filesystem::path& from);

/// The loopback profile for processes started from here: FindLoopbackDdsUri(SelfDir()), else
/// the one this build was configured with.
std::string DefaultDdsUri();

/// Sets CYCLONEDDS_URI to DefaultDdsUri() when the caller has none (or an empty one), so this
/// process and every child it starts use the loopback profile unless the user chose one.
void EnsureLoopbackDds();

/// The environment of a child: the caller's, CYCLONEDDS_URI = `default_dds_uri` when the
/// caller has none (and `default_dds_uri` is not empty), DERIVLAB_OUT = `out_dir` when not
/// empty, then `extra` ("NAME=value", overriding; entries without a name are skipped).
/// Sorted "NAME=value" strings.
std::vector<std::string> ChildEnvironment(const std::vector<std::string>& extra,
                                          const std::string& default_dds_uri,
                                          const std::string& out_dir = "");

}  // namespace derivlab::process
