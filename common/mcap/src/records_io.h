#pragma once
// Each MCAP record's content in its on-disk layout: Append* writes a whole record (opcode,
// length, content) to a buffer; Parse* reads a record's content (after opcode and length).
// The Parse functions throw detail::FieldError naming the file offset of a field that does
// not fit in its record.

#include "bytes.h"
#include "derivlab/mcap/records.h"

namespace derivlab::mcap::detail {

/// The fields of a Chunk record; `records` points into the file's bytes.
struct ChunkView {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  const std::uint8_t* records = nullptr;
  std::uint64_t records_size = 0;
  std::uint64_t records_offset = 0;  ///< file offset of the records field's first byte
};

/// The Footer's fields.
struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

/// A Summary Offset record: where the group of summary records with one opcode is.
struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

/// Bytes of a record's opcode and length prefix.
inline constexpr std::uint64_t kRecordPrefix = 9;
/// Bytes of the Footer record (prefix and content) and of the trailing magic.
inline constexpr std::uint64_t kFooterRecord = kRecordPrefix + 8 + 8 + 4;

void AppendHeader(Bytes& out, const Header& h);
void AppendSchema(Bytes& out, const Schema& s);
void AppendChannel(Bytes& out, const Channel& c);
/// A Message record with `data` as its payload.
void AppendMessage(Bytes& out, const Message& m, const std::uint8_t* data, std::size_t size);
/// A Chunk record around `records` (already compressed with `compression`).
void AppendChunk(Bytes& out, const ChunkView& c);
/// A Message Index record: (log time, offset in the uncompressed chunk) of each message.
void AppendMessageIndex(Bytes& out, std::uint16_t channel_id,
                        const std::vector<std::pair<std::uint64_t, std::uint64_t>>& entries);
void AppendChunkIndex(Bytes& out, const ChunkIndex& c);
/// An Attachment record with its CRC over every field before it.
void AppendAttachment(Bytes& out, const Attachment& a);
void AppendAttachmentIndex(Bytes& out, const AttachmentIndex& a);
void AppendStatistics(Bytes& out, const Statistics& s);
void AppendMetadata(Bytes& out, const Metadata& m);
void AppendMetadataIndex(Bytes& out, const MetadataIndex& m);
void AppendSummaryOffset(Bytes& out, const SummaryOffset& s);
void AppendDataEnd(Bytes& out, std::uint32_t data_section_crc);
/// The Footer's opcode, length, summary_start and summary_offset_start: the bytes its
/// summary_crc covers after the summary itself.
void AppendFooterPrefix(Bytes& out, const Footer& f);

Header ParseHeader(ByteReader& r);
Schema ParseSchema(ByteReader& r);
Channel ParseChannel(ByteReader& r);
/// A Message record's fields; `data` takes the rest of the record.
Message ParseMessage(ByteReader& r);
ChunkView ParseChunk(ByteReader& r);
/// An Attachment; `stored_crc` is the record's CRC (0: none), `computed_crc` the CRC of its fields.
Attachment ParseAttachment(ByteReader& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc);
Metadata ParseMetadata(ByteReader& r);
Statistics ParseStatistics(ByteReader& r);
ChunkIndex ParseChunkIndex(ByteReader& r);
AttachmentIndex ParseAttachmentIndex(ByteReader& r);
MetadataIndex ParseMetadataIndex(ByteReader& r);
Footer ParseFooter(ByteReader& r);

}  // namespace derivlab::mcap::detail
