// The MCAP reader: a front-to-back scan of the data section that stops at the first record it
// cannot trust, then the summary (if its CRC matches), then a cross-check of the two.
#include "derivlab/mcap/reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>

#include "derivlab/mcap/crc32.h"
#include "records_io.h"

namespace derivlab::mcap {
namespace {

using detail::ByteReader;
using detail::FieldError;
using detail::kRecordPrefix;

std::string Hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

// Up to 8 bytes as C escapes ("\x89MCAP0\r\n", "PK\x03\x04...") for a wrong-magic message.
std::string Escaped(const std::uint8_t* p, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t b = p[i];
    if (b == '\r') {
      out += "\\r";
    } else if (b == '\n') {
      out += "\\n";
    } else if (b >= 0x20 && b < 0x7F && b != '\\') {
      out += static_cast<char>(b);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", b);
      out += buf;
    }
  }
  return out;
}

/// One record's frame: its opcode and content, at file offset `offset`.
struct Frame {
  std::uint64_t offset = 0;
  std::uint8_t opcode = 0;
  const std::uint8_t* content = nullptr;
  std::uint64_t length = 0;
  std::uint64_t end() const { return offset + kRecordPrefix + length; }
  std::string name() const { return OpcodeName(opcode); }
};

/// What one chunk held; moved into the Recording once the whole chunk checked out.
struct ChunkContents {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Message> messages;
};

class Scanner {
 public:
  Scanner(const std::uint8_t* data, std::size_t size, const ReadOptions& options, Recording& rec)
      : data_(data), size_(size), options_(options), rec_(rec) {}

  void Run() {
    if (!CheckMagic()) return;
    const bool data_ok = ScanDataSection();
    ReadSummary(data_ok);
    ComputeStatistics();
    if (data_ok && rec_.summary_statistics) CrossCheck();
  }

 private:
  bool Fail(std::uint64_t offset, std::string what) {
    rec_.problems.push_back(Problem{offset, std::move(what)});
    return false;
  }

  bool CheckMagic() {
    if (size_ >= kMagic.size() && std::equal(kMagic.begin(), kMagic.end(), data_)) return true;
    return Fail(0, std::string("magic expected ") + kMagicText + ", found \"" +
                       Escaped(data_, std::min<std::size_t>(size_, kMagic.size())) + "\"" +
                       (size_ < kMagic.size() ? " (file size " + std::to_string(size_) + ")" : ""));
  }

  // Frames the record at `offset`, inside [0, limit). False (with a Problem) when its opcode
  // and length, or its content, do not fit.
  bool FrameAt(std::uint64_t offset, std::uint64_t limit, Frame& f) {
    if (limit - offset < kRecordPrefix) {
      return Fail(offset, "record needs " + std::to_string(kRecordPrefix) +
                              " bytes of opcode and length, the file has " +
                              std::to_string(limit - offset) + " left (size " +
                              std::to_string(size_) + ")");
    }
    f.offset = offset;
    f.opcode = data_[offset];
    f.length = 0;
    for (int i = 0; i < 8; ++i) f.length |= std::uint64_t{data_[offset + 1 + i]} << (8 * i);
    if (f.length > limit - offset - kRecordPrefix) {
      return Fail(offset, f.name() + " record length " + std::to_string(f.length) +
                              " runs past the end of the " +
                              (limit == size_ ? "file (size " + std::to_string(size_) + ")"
                                              : "summary (ends at " + std::to_string(limit) + ")"));
    }
    f.content = data_ + offset + kRecordPrefix;
    return true;
  }

  bool ScanDataSection() {
    Frame f;
    if (!FrameAt(kMagic.size(), size_, f)) return false;
    if (f.opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
      return Fail(f.offset, "Header record expected after the magic, found " + f.name());
    }
    if (!Parse(f, [&](ByteReader& r) { rec_.header = detail::ParseHeader(r); })) return false;
    std::uint64_t pos = f.end();
    while (true) {
      if (pos == size_) {
        return Fail(pos,
                    "the file ends without a Data End record (its writer did not close "
                    "it); every complete chunk before this offset was read");
      }
      if (!FrameAt(pos, size_, f)) return false;
      bool ok = true;
      switch (static_cast<Opcode>(f.opcode)) {
        case Opcode::kSchema:
          ok = Parse(f, [&](ByteReader& r) { AddSchema(detail::ParseSchema(r)); });
          break;
        case Opcode::kChannel:
          ok = Parse(f, [&](ByteReader& r) { AddChannel(detail::ParseChannel(r)); });
          break;
        case Opcode::kMessage:
          ok = Parse(f, [&](ByteReader& r) { Deliver(detail::ParseMessage(r)); });
          break;
        case Opcode::kChunk:
          ok = ReadChunk(f);
          break;
        case Opcode::kAttachment:
          ok = ReadAttachment(f);
          break;
        case Opcode::kMetadata:
          ok = Parse(f, [&](ByteReader& r) { rec_.metadata.push_back(detail::ParseMetadata(r)); });
          break;
        case Opcode::kDataEnd:
          return ReadDataEnd(f);
        case Opcode::kFooter:
          return Fail(f.offset, "Footer found before the Data End record");
        default:
          break;  // Message Index records and records of later versions: skipped
      }
      if (!ok) return false;
      pos = f.end();
    }
  }

  // Runs `parse` on the record's content; a field that does not fit becomes a Problem.
  template <typename F>
  bool Parse(const Frame& f, F&& parse) {
    ByteReader r(f.content, f.length, f.offset + kRecordPrefix);
    try {
      parse(r);
    } catch (const FieldError& e) {
      return Fail(e.offset(),
                  f.name() + " record at offset " + std::to_string(f.offset) + ": " + e.what());
    }
    return true;
  }

  // Counts a message that checked out, hands it to on_message and keeps it if asked to.
  void Deliver(Message m) {
    Statistics& s = rec_.statistics;
    const bool first = s.message_count == 0;
    s.message_start_time_ns =
        first ? m.log_time_ns : std::min(s.message_start_time_ns, m.log_time_ns);
    s.message_end_time_ns = first ? m.log_time_ns : std::max(s.message_end_time_ns, m.log_time_ns);
    ++s.message_count;
    ++s.channel_message_counts[m.channel_id];
    if (options_.on_message) options_.on_message(m, rec_);
    if (options_.keep_messages) rec_.messages.push_back(std::move(m));
  }

  void AddSchema(Schema s) {
    if (s.id != 0) rec_.schemas.emplace(s.id, std::move(s));  // id 0 is invalid: ignored
  }
  void AddChannel(Channel c) { rec_.channels.emplace(c.id, std::move(c)); }

  bool ReadChunk(const Frame& f) {
    detail::ChunkView c;
    if (!Parse(f, [&](ByteReader& r) { c = detail::ParseChunk(r); })) return false;
    const std::uint8_t* records = nullptr;
    if (c.compression.empty()) {
      if (c.records_size != c.uncompressed_size) {
        return Fail(f.offset, "uncompressed chunk holds " + std::to_string(c.records_size) +
                                  " bytes of records, its uncompressed_size says " +
                                  std::to_string(c.uncompressed_size));
      }
      records = c.records;
    } else if (c.compression == "zstd") {
      if (!Decompress(f, c)) return false;
      records = buffer_.data();
    } else {
      return Fail(f.offset, "chunk compression \"" + c.compression +
                                "\" is not supported (expected \"zstd\" or \"\")");
    }
    if (c.uncompressed_crc != 0) {
      const std::uint32_t crc = ComputeCrc32(records, c.uncompressed_size);
      if (crc != c.uncompressed_crc) {
        return Fail(f.offset, "chunk CRC " + Hex32(crc) + " of the uncompressed records does " +
                                  "not match the recorded " + Hex32(c.uncompressed_crc));
      }
    }
    ChunkContents contents;
    if (!ReadChunkRecords(f, records, c.uncompressed_size, contents)) return false;
    for (auto& s : contents.schemas) AddSchema(std::move(s));
    for (auto& ch : contents.channels) AddChannel(std::move(ch));
    for (auto& m : contents.messages) Deliver(std::move(m));
    ++rec_.chunks_read;
    return true;
  }

  bool Decompress(const Frame& f, const detail::ChunkView& c) {
    // A corrupt size must not make the reader allocate without bound: zstd frames written by
    // derivlab (and every other writer) record their content size.
    const unsigned long long frame = ZSTD_getFrameContentSize(c.records, c.records_size);
    if (frame == ZSTD_CONTENTSIZE_ERROR) {
      return Fail(c.records_offset, "chunk records are not a zstd frame");
    }
    if (frame != ZSTD_CONTENTSIZE_UNKNOWN && frame != c.uncompressed_size) {
      return Fail(f.offset, "chunk uncompressed_size " + std::to_string(c.uncompressed_size) +
                                " does not match its zstd frame's " + std::to_string(frame));
    }
    if (c.uncompressed_size > (std::uint64_t{1} << 32)) {
      return Fail(f.offset, "chunk uncompressed_size " + std::to_string(c.uncompressed_size) +
                                " is above 4 GiB");
    }
    buffer_.resize(c.uncompressed_size);
    const std::size_t n =
        ZSTD_decompress(buffer_.data(), buffer_.size(), c.records, c.records_size);
    if (ZSTD_isError(n)) {
      return Fail(c.records_offset, std::string("zstd cannot decompress the chunk's records: ") +
                                        ZSTD_getErrorName(n));
    }
    if (n != c.uncompressed_size) {
      return Fail(f.offset, "chunk records decompress to " + std::to_string(n) +
                                " bytes, expected uncompressed_size " +
                                std::to_string(c.uncompressed_size));
    }
    return true;
  }

  // The Schema, Channel and Message records inside one chunk's uncompressed records.
  bool ReadChunkRecords(const Frame& chunk, const std::uint8_t* records, std::uint64_t size,
                        ChunkContents& out) {
    std::uint64_t pos = 0;
    const auto where = [&](std::uint64_t at) {
      return "chunk record at byte " + std::to_string(at) + " of the uncompressed records: ";
    };
    while (pos < size) {
      if (size - pos < kRecordPrefix) {
        return Fail(chunk.offset, where(pos) + "needs 9 bytes of opcode and length, " +
                                      std::to_string(size - pos) + " left");
      }
      const std::uint8_t opcode = records[pos];
      std::uint64_t length = 0;
      for (int i = 0; i < 8; ++i) length |= std::uint64_t{records[pos + 1 + i]} << (8 * i);
      if (length > size - pos - kRecordPrefix) {
        return Fail(chunk.offset, where(pos) + OpcodeName(opcode) + " length " +
                                      std::to_string(length) + " runs past the chunk's end");
      }
      ByteReader r(records + pos + kRecordPrefix, length, pos + kRecordPrefix);
      try {
        switch (static_cast<Opcode>(opcode)) {
          case Opcode::kSchema:
            out.schemas.push_back(detail::ParseSchema(r));
            break;
          case Opcode::kChannel:
            out.channels.push_back(detail::ParseChannel(r));
            break;
          case Opcode::kMessage:
            out.messages.push_back(detail::ParseMessage(r));
            break;
          default:
            return Fail(chunk.offset, where(pos) + OpcodeName(opcode) +
                                          " is not allowed in a chunk (Schema, Channel, Message)");
        }
      } catch (const FieldError& e) {
        return Fail(chunk.offset, where(pos) + e.what());
      }
      pos += kRecordPrefix + length;
    }
    return true;
  }

  bool ReadAttachment(const Frame& f) {
    Attachment a;
    std::uint32_t stored = 0;
    std::uint32_t computed = 0;
    if (!Parse(f, [&](ByteReader& r) { a = detail::ParseAttachment(r, stored, computed); })) {
      return false;
    }
    if (stored != 0 && stored != computed) {
      return Fail(f.offset, "attachment \"" + a.name + "\" CRC " + Hex32(computed) +
                                " does not match the recorded " + Hex32(stored));
    }
    rec_.attachments.push_back(std::move(a));
    return true;
  }

  bool ReadDataEnd(const Frame& f) {
    std::uint32_t stored = 0;
    if (!Parse(f, [&](ByteReader& r) { stored = r.U32("Data End data_section_crc"); })) {
      return false;
    }
    rec_.data_end_found = true;
    // The data section CRC covers every byte from the leading magic up to Data End.
    if (stored != 0) {
      const std::uint32_t crc = ComputeCrc32(data_, f.offset);
      if (crc != stored) {
        return Fail(f.offset, "data section CRC " + Hex32(crc) + " does not match the recorded " +
                                  Hex32(stored));
      }
    }
    return true;
  }

  // The Footer, and the summary it points to if its CRC matches. A missing Footer is a
  // problem only when the data section was complete (otherwise the scan said why).
  void ReadSummary(bool data_ok) {
    const std::uint64_t tail = detail::kFooterRecord + kMagic.size();
    if (size_ < kMagic.size() + tail) {
      if (data_ok) Fail(size_, "the file ends before its Footer and trailing magic");
      return;
    }
    const std::uint64_t magic_at = size_ - kMagic.size();
    if (!std::equal(kMagic.begin(), kMagic.end(), data_ + magic_at)) {
      if (data_ok) {
        Fail(magic_at, std::string("trailing magic expected ") + kMagicText + ", found \"" +
                           Escaped(data_ + magic_at, kMagic.size()) + "\"");
      }
      return;
    }
    const std::uint64_t footer_at = size_ - tail;
    Frame f;
    if (!FrameAt(footer_at, magic_at, f)) return;
    if (f.opcode != static_cast<std::uint8_t>(Opcode::kFooter) || f.length != 20) {
      if (data_ok) Fail(footer_at, "Footer record expected before the trailing magic");
      return;
    }
    detail::Footer footer;
    if (!Parse(f, [&](ByteReader& r) { footer = detail::ParseFooter(r); })) return;
    if (footer.summary_start == 0) return;  // a file without summary
    if (footer.summary_start > footer_at ||
        (footer.summary_offset_start != 0 && (footer.summary_offset_start < footer.summary_start ||
                                              footer.summary_offset_start > footer_at))) {
      Fail(footer_at, "Footer summary_start " + std::to_string(footer.summary_start) +
                          " or summary_offset_start " +
                          std::to_string(footer.summary_offset_start) +
                          " lies outside the file's summary");
      return;
    }
    if (footer.summary_crc != 0) {
      // From the summary's start to the Footer's summary_crc field.
      const std::uint64_t covered = footer_at + kRecordPrefix + 16 - footer.summary_start;
      const std::uint32_t crc = ComputeCrc32(data_ + footer.summary_start, covered);
      if (crc != footer.summary_crc) {
        Fail(footer_at, "summary CRC " + Hex32(crc) + " does not match the recorded " +
                            Hex32(footer.summary_crc) + "; the summary is not used");
        return;
      }
    }
    const std::uint64_t end =
        footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_at;
    rec_.summary_intact = ReadSummaryRecords(footer.summary_start, end);
    if (rec_.summary_intact) rec_.summary_statistics = summary_stats_;
  }

  bool ReadSummaryRecords(std::uint64_t pos, std::uint64_t end) {
    Frame f;
    while (pos < end) {
      if (!FrameAt(pos, end, f)) return false;
      bool ok = true;
      switch (static_cast<Opcode>(f.opcode)) {
        case Opcode::kSchema:
          ok = Parse(f, [&](ByteReader& r) { AddSchema(detail::ParseSchema(r)); });
          break;
        case Opcode::kChannel:
          ok = Parse(f, [&](ByteReader& r) { AddChannel(detail::ParseChannel(r)); });
          break;
        case Opcode::kStatistics:
          stats_at_ = f.offset;
          ok = Parse(f, [&](ByteReader& r) { summary_stats_ = detail::ParseStatistics(r); });
          break;
        case Opcode::kChunkIndex:
          ok = Parse(
              f, [&](ByteReader& r) { rec_.chunk_indexes.push_back(detail::ParseChunkIndex(r)); });
          break;
        case Opcode::kAttachmentIndex:
          ok = Parse(f, [&](ByteReader& r) {
            rec_.attachment_indexes.push_back(detail::ParseAttachmentIndex(r));
          });
          break;
        case Opcode::kMetadataIndex:
          ok = Parse(f, [&](ByteReader& r) {
            rec_.metadata_indexes.push_back(detail::ParseMetadataIndex(r));
          });
          break;
        default:
          break;
      }
      if (!ok) return false;
      pos = f.end();
    }
    return true;
  }

  // Recording::statistics: the counts of what the scan delivered (Deliver counted messages).
  void ComputeStatistics() {
    Statistics& s = rec_.statistics;
    s.schema_count = static_cast<std::uint16_t>(rec_.schemas.size());
    s.channel_count = static_cast<std::uint32_t>(rec_.channels.size());
    s.attachment_count = static_cast<std::uint32_t>(rec_.attachments.size());
    s.metadata_count = static_cast<std::uint32_t>(rec_.metadata.size());
    s.chunk_count = rec_.chunks_read;
  }

  // A sound data section must hold what the summary's Statistics promise.
  void CrossCheck() {
    const Statistics& want = *rec_.summary_statistics;
    const Statistics& got = rec_.statistics;
    const auto check = [&](const char* what, std::uint64_t w, std::uint64_t g) {
      if (w != g) {
        Fail(stats_at_, std::string("Statistics ") + what + " " + std::to_string(w) +
                            " does not match the " + std::to_string(g) + " in the data section");
      }
    };
    check("message_count", want.message_count, got.message_count);
    check("chunk_count", want.chunk_count, got.chunk_count);
    check("attachment_count", want.attachment_count, got.attachment_count);
    check("metadata_count", want.metadata_count, got.metadata_count);
    for (const auto& [id, n] : want.channel_message_counts) {
      const auto it = got.channel_message_counts.find(id);
      const std::string what = "message count of channel " + std::to_string(id);
      check(what.c_str(), n, it == got.channel_message_counts.end() ? 0 : it->second);
    }
  }

  const std::uint8_t* data_;
  std::size_t size_;
  const ReadOptions& options_;
  Recording& rec_;
  Bytes buffer_;  ///< a zstd chunk's records, decompressed
  std::optional<Statistics> summary_stats_;
  std::uint64_t stats_at_ = 0;
};

}  // namespace

std::vector<const Message*> Recording::MessagesInLogTimeOrder() const {
  std::vector<const Message*> out;
  out.reserve(messages.size());
  for (const Message& m : messages) out.push_back(&m);
  std::stable_sort(out.begin(), out.end(), [](const Message* a, const Message* b) {
    return a->log_time_ns < b->log_time_ns;
  });
  return out;
}

const Channel* Recording::ChannelOf(const Message& m) const {
  const auto it = channels.find(m.channel_id);
  return it == channels.end() ? nullptr : &it->second;
}

const Schema* Recording::SchemaOf(const Channel& channel) const {
  const auto it = schemas.find(channel.schema_id);
  return it == schemas.end() ? nullptr : &it->second;
}

std::string Recording::Describe(const Problem& p) const {
  return file + ": offset " + std::to_string(p.offset) + ": " + p.what;
}

Recording ReadBytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                    const ReadOptions& options) {
  Recording rec;
  rec.file = name;
  rec.file_size = size;
  Scanner(data, size, options, rec).Run();
  return rec;
}

namespace {

/// A file's bytes, read into memory for the duration of a read (not mapped: a file that is
/// truncated while it is read would raise SIGBUS on a mapped page past its new end). Read with
/// pread in large blocks up to the size fstat gave; a file that shrinks meanwhile is read up
/// to where it ends (the scanner then reports the truncation like any cut file), one that grows
/// up to the size it had.
class FileImage {
 public:
  explicit FileImage(const std::filesystem::path& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) Fail(path, "cannot open");
    struct stat st {};
    if (::fstat(fd_, &st) != 0) Fail(path, "cannot stat");
    if (S_ISDIR(st.st_mode)) {
      errno = EISDIR;
      Fail(path, "cannot read");
    }
    const auto want = static_cast<std::size_t>(st.st_size);
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
    data_.reset(new std::uint8_t[want == 0 ? 1 : want]);  // not value-initialised: read over
    constexpr std::size_t kBlock = std::size_t{8} << 20;
    while (size_ < want) {
      const ssize_t n = ::pread(fd_, data_.get() + size_, std::min(kBlock, want - size_),
                                static_cast<off_t>(size_));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) Fail(path, "cannot read");
      if (n == 0) break;  // truncated since fstat
      size_ += static_cast<std::size_t>(n);
    }
    ::close(fd_);
    fd_ = -1;
  }
  ~FileImage() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileImage(const FileImage&) = delete;
  FileImage& operator=(const FileImage&) = delete;
  const std::uint8_t* data() const { return data_.get(); }
  std::size_t size() const { return size_; }

 private:
  [[noreturn]] void Fail(const std::filesystem::path& path, const char* what) {
    const int err = errno;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw ReadError(path.string() + ": " + what + ": " + std::strerror(err));
  }
  int fd_ = -1;
  std::unique_ptr<std::uint8_t[]> data_;
  std::size_t size_ = 0;
};

}  // namespace

Recording ReadFile(const std::filesystem::path& path, const ReadOptions& options) {
  const FileImage file(path);
  return ReadBytes(file.data(), file.size(), path.string(), options);
}

}  // namespace derivlab::mcap
