#pragma once
/// @file
/// An MCAP writer: messages grouped in chunks (zstd-compressed or stored), each chunk followed
/// by its Message Index records; on Close() the Data End record, the summary section (Schema,
/// Channel, Statistics, Metadata Index, Attachment Index, Chunk Index, then Summary Offset
/// records) and the Footer. A chunk is written out when it reaches
/// WriterOptions::chunk_size_bytes, when its messages span max_chunk_duration_ns of log time,
/// or on Flush(): a process killed after a Flush() leaves every chunk written so far readable
/// (mcap::ReadFile scans a file without a summary).

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "derivlab/mcap/crc32.h"
#include "derivlab/mcap/records.h"
#include "derivlab/mcap/sink.h"

namespace derivlab::mcap {

/// How chunk records are compressed.
enum class Compression { kNone, kZstd };

/// The writer's settings; the defaults suit the recorder.
struct WriterOptions {
  Compression compression = Compression::kZstd;
  int zstd_level = 3;  ///< zstd's default level (1 = fastest .. 19)
  /// A chunk is written when its uncompressed records reach this size (bytes).
  std::uint64_t chunk_size_bytes = 1 << 20;
  /// A chunk is written when a message's log time is this far from the chunk's first message
  /// (ns); 0: no limit. Checked when a message arrives: to bound what a killed process loses
  /// in wall time while no message comes, call Flush() on a timer as well.
  std::uint64_t max_chunk_duration_ns = 0;
  std::string profile;  ///< the Header's profile ("": none)
};

/// Writes one MCAP file. Not thread-safe: one thread writes. Every method that writes throws
/// WriteError (the sink's errors, naming the file) or std::invalid_argument (an unknown
/// channel or schema id, with the id).
class Writer {
 public:
  /// Creates `path` and writes the magic and the Header. Throws WriteError naming the path
  /// when it cannot be created.
  Writer(const std::filesystem::path& path, WriterOptions options = {});
  /// Writes to `sink` (MemorySink for tests).
  Writer(std::unique_ptr<Sink> sink, WriterOptions options = {});
  /// Closes the file if Close() was not called, ignoring errors.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Registers a schema (`encoding` "omgidl", `data` the IDL text); returns its id (1, 2, ...).
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  /// Registers a channel on `topic` with the schema `schema_id` (0: none); returns its id
  /// (1, 2, ...). Throws std::invalid_argument for an unknown schema id.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding, const KeyValues& metadata = {});
  /// Adds a message (`data`, `size` bytes) to the open chunk; its Schema and Channel records go
  /// into the chunk before the channel's first message. Throws std::invalid_argument for an
  /// unknown channel id.
  void WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                    std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);
  void WriteMessage(const Message& m) {
    WriteMessage(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data.data(),
                 m.data.size());
  }
  /// Writes a Metadata record (outside chunks).
  void WriteMetadata(const Metadata& metadata);
  /// Writes an Attachment record with its CRC (outside chunks).
  void WriteAttachment(const Attachment& attachment);
  /// Writes the open chunk (if it has any record) and hands every byte to the OS (write(2), no
  /// fsync: a killed process loses nothing written before, a power cut may).
  void Flush();
  /// Writes the open chunk, Data End, the summary, the Footer and the trailing magic, and
  /// closes the sink. Idempotent.
  void Close();

  /// The counts so far (what the Statistics record will hold).
  const Statistics& statistics() const { return stats_; }
  /// Bytes written to the sink so far (the open chunk is not counted).
  std::uint64_t bytes_written() const { return position_; }

 private:
  struct OpenChunk;
  void Put(const Bytes& bytes);
  void WriteChunk();
  void WriteMessageIndexes(ChunkIndex& index);
  void WriteSummary();
  void RequireOpen() const;

  std::unique_ptr<Sink> sink_;
  WriterOptions options_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<bool> channel_written_;  ///< by channel id: its records are in a chunk
  std::vector<bool> schema_written_;   ///< by schema id
  std::unique_ptr<OpenChunk> chunk_;
  Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::uint64_t position_ = 0;  ///< file offset of the next byte
  Crc32 crc_;  ///< of the data section, then (from the summary's start) of the summary
  bool closed_ = false;
  Bytes scratch_;
};

}  // namespace derivlab::mcap
