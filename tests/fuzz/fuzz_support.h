#pragma once
/// @file
/// Helpers the libFuzzer harnesses share.

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace derivlab::fuzz {

/// Stops the run with `what` on stderr: libFuzzer keeps the input that got here as a crash.
[[noreturn]] inline void Fail(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

/// A scratch folder of this process (removed at exit), for loaders that read a file. It is in
/// /dev/shm when there is one: the input is rewritten for every run, and on a disk file system
/// that truncate and rewrite (ext4 flushes a file replaced by truncation at its close) cost
/// more than the loader itself.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    const std::filesystem::path shm = "/dev/shm";
    const bool memory = std::filesystem::is_directory(shm, ec) && ::access(shm.c_str(), W_OK) == 0;
    auto d = (memory ? shm : std::filesystem::temp_directory_path()) /
             ("derivlab-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to `name` in ScratchDir() and returns its path.
inline std::filesystem::path WriteScratch(const std::string& name, const void* data,
                                          std::size_t size) {
  const auto path = ScratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) Fail("cannot write " + path.string());
  return path;
}

}  // namespace derivlab::fuzz
