#pragma once
/// @file
/// Where an MCAP writer's bytes go: a file (buffered, plain POSIX write(2)) or memory. A failed
/// write (a full disk: ENOSPC) throws WriteError naming the file and the errno text.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace derivlab::mcap {

/// A write to an MCAP file failed: "run.mcap: write failed: No space left on device".
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A byte stream written front to back.
class Sink {
 public:
  virtual ~Sink() = default;
  /// Appends `size` bytes. Throws WriteError.
  virtual void Write(const std::uint8_t* data, std::size_t size) = 0;
  /// Hands every byte written so far to the operating system (a killed process loses none of
  /// them). Throws WriteError.
  virtual void Flush() = 0;
  /// Flushes and releases the file. Throws WriteError. Idempotent.
  virtual void Close() = 0;
  /// What the sink writes to, for error messages ("run.mcap", "memory").
  virtual std::string Name() const = 0;
};

/// A file created (or truncated) at `path`, written through a 1 MiB buffer.
class FileSink final : public Sink {
 public:
  /// Opens `path` for writing. Throws WriteError naming the path and the errno text.
  explicit FileSink(const std::filesystem::path& path);
  ~FileSink() override;  ///< closes the file, ignoring errors (call Close() to see them)
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;
  void Write(const std::uint8_t* data, std::size_t size) override;
  void Flush() override;
  void Close() override;
  std::string Name() const override { return path_.string(); }

 private:
  void WriteAll(const std::uint8_t* data, std::size_t size);
  [[noreturn]] void Fail(const char* what, int err) const;
  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<std::uint8_t> buffer_;
};

/// A growing buffer in memory (tests, benchmarks).
class MemorySink final : public Sink {
 public:
  /// `reserve_bytes`: capacity allocated up front (a benchmark keeps page faults out).
  explicit MemorySink(std::size_t reserve_bytes = 0) { bytes_.reserve(reserve_bytes); }
  void Write(const std::uint8_t* data, std::size_t size) override {
    bytes_.insert(bytes_.end(), data, data + size);
  }
  void Flush() override {}
  void Close() override {}
  std::string Name() const override { return "memory"; }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

}  // namespace derivlab::mcap
