#include "derivlab/mcap/sink.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace derivlab::mcap {
namespace {
constexpr std::size_t kBufferBytes = 1 << 20;
}  // namespace

FileSink::FileSink(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot create the file", errno);
  buffer_.reserve(kBufferBytes);
}

FileSink::~FileSink() {
  try {
    Close();
  } catch (const WriteError&) {
    // A destructor never throws; Close() reports the error to a caller that asks.
  }
}

void FileSink::Fail(const char* what, int err) const {
  throw WriteError(path_.string() + ": " + what + ": " + std::strerror(err));
}

void FileSink::Write(const std::uint8_t* data, std::size_t size) {
  if (fd_ < 0) throw WriteError(path_.string() + ": write after close");
  if (buffer_.size() + size > kBufferBytes) {
    Flush();
    if (size >= kBufferBytes) {
      WriteAll(data, size);  // a large record goes straight to the file
      return;
    }
  }
  buffer_.insert(buffer_.end(), data, data + size);
}

void FileSink::WriteAll(const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd_, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail("write failed", errno);
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void FileSink::Flush() {
  if (fd_ < 0 || buffer_.empty()) return;
  // Drop the buffer before writing: after a failed write the same bytes are not written again
  // by the destructor's Close().
  std::vector<std::uint8_t> pending;
  pending.swap(buffer_);
  buffer_.reserve(kBufferBytes);
  WriteAll(pending.data(), pending.size());
}

void FileSink::Close() {
  if (fd_ < 0) return;
  try {
    Flush();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) Fail("close failed", errno);
}

}  // namespace derivlab::mcap
