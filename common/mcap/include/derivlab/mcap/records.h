#pragma once
/// @file
/// The records of an MCAP file (https://mcap.dev/spec, major version 0) as plain structs.
/// Every integer is little-endian on disk; times are nanoseconds since an epoch the writer
/// chooses (derivlab: the lab's clock, CLOCK_REALTIME).

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace derivlab::mcap {

/// The 8 bytes an MCAP file starts and ends with: 0x89 "MCAP" '0' "\r\n" ('0': major version).
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
/// kMagic written for people: "\x89MCAP0\r\n".
inline constexpr const char* kMagicText = "\\x89MCAP0\\r\\n";

/// The record types (the first byte of every record).
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// The record's name as the specification spells it ("Chunk Index"), "opcode 0x42" otherwise.
std::string OpcodeName(std::uint8_t opcode);

/// Bytes as they are stored (message payloads, schema text, attachment contents).
using Bytes = std::vector<std::uint8_t>;
/// A string-to-string map (channel metadata, Metadata records), sorted by key.
using KeyValues = std::map<std::string, std::string>;

/// Header: the first record; `library` names the writer ("derivlab 0.2.0").
struct Header {
  std::string profile;  ///< "" for derivlab's files (no well-known profile)
  std::string library;
};

/// Schema: how the messages of channels that refer to it are laid out. id 0 is reserved.
struct Schema {
  std::uint16_t id = 0;
  std::string name;      ///< the type's name, "derivlab::msg::Sample"
  std::string encoding;  ///< "omgidl", "ros2msg", "jsonschema", ...
  Bytes data;            ///< the schema text (an IDL file for "omgidl")
};

/// Channel: one stream of messages on a topic.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< "cdr" for DDS samples
  KeyValues metadata;
};

/// Message: one timestamped payload on a channel.
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;         ///< the publisher's counter (or the recorder's)
  std::uint64_t log_time_ns = 0;      ///< when it was recorded
  std::uint64_t publish_time_ns = 0;  ///< when it was published (= log time if unknown)
  Bytes data;
};

/// Metadata: a named string map (run id, configuration, versions).
struct Metadata {
  std::string name;
  KeyValues metadata;
};

/// Attachment: a named file stored beside the messages (a config, a report).
struct Attachment {
  std::uint64_t log_time_ns = 0;
  std::uint64_t create_time_ns = 0;  ///< 0 if unknown
  std::string name;
  std::string media_type;  ///< MIME type, "text/plain"
  Bytes data;
};

/// Statistics: the counts of the whole file (summary section).
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;  ///< earliest log time, 0 without messages
  std::uint64_t message_end_time_ns = 0;    ///< latest log time, 0 without messages
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// Chunk Index: where a chunk and its Message Index records are (summary section).
struct ChunkIndex {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record's opcode
  std::uint64_t chunk_length = 0;        ///< the whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< channel -> file offset
  std::uint64_t message_index_length = 0;  ///< bytes of all Message Index records after it
  std::string compression;                 ///< "zstd" or "" (none)
  std::uint64_t compressed_size = 0;       ///< bytes of the chunk's records field on disk
  std::uint64_t uncompressed_size = 0;
};

/// Attachment Index: where an attachment is (summary section).
struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t create_time_ns = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

/// Metadata Index: where a Metadata record is (summary section).
struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

}  // namespace derivlab::mcap
