// Record layouts, field by field in the order of the MCAP specification's tables.
#include "records_io.h"

#include <cstdio>

#include "derivlab/mcap/crc32.h"

namespace derivlab::mcap {

std::string OpcodeName(std::uint8_t opcode) {
  static const char* const kNames[] = {"",           "Header",           "Footer",
                                       "Schema",     "Channel",          "Message",
                                       "Chunk",      "Message Index",    "Chunk Index",
                                       "Attachment", "Attachment Index", "Statistics",
                                       "Metadata",   "Metadata Index",   "Summary Offset",
                                       "Data End"};
  if (opcode >= 1 && opcode <= 0x0F) return kNames[opcode];
  char buf[24];
  std::snprintf(buf, sizeof buf, "opcode 0x%02x", opcode);
  return buf;
}

namespace detail {

void AppendHeader(Bytes& out, const Header& h) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kHeader);
  w.Str(h.profile);
  w.Str(h.library);
  w.EndRecord(at);
}

void AppendSchema(Bytes& out, const Schema& s) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kSchema);
  w.U16(s.id);
  w.Str(s.name);
  w.Str(s.encoding);
  w.Bytes32(s.data);
  w.EndRecord(at);
}

void AppendChannel(Bytes& out, const Channel& c) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kChannel);
  w.U16(c.id);
  w.U16(c.schema_id);
  w.Str(c.topic);
  w.Str(c.message_encoding);
  w.StrMap(c.metadata);
  w.EndRecord(at);
}

void AppendMessage(Bytes& out, const Message& m, const std::uint8_t* data, std::size_t size) {
  ByteWriter w(out);
  w.U8(static_cast<std::uint8_t>(Opcode::kMessage));
  w.U64(2 + 4 + 8 + 8 + size);
  w.U16(m.channel_id);
  w.U32(m.sequence);
  w.U64(m.log_time_ns);
  w.U64(m.publish_time_ns);
  w.Raw(data, size);
}

void AppendChunk(Bytes& out, const ChunkView& c) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kChunk);
  w.U64(c.message_start_time_ns);
  w.U64(c.message_end_time_ns);
  w.U64(c.uncompressed_size);
  w.U32(c.uncompressed_crc);
  w.Str(c.compression);
  w.U64(c.records_size);
  w.Raw(c.records, c.records_size);
  w.EndRecord(at);
}

void AppendMessageIndex(Bytes& out, std::uint16_t channel_id,
                        const std::vector<std::pair<std::uint64_t, std::uint64_t>>& entries) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kMessageIndex);
  w.U16(channel_id);
  w.U32(static_cast<std::uint32_t>(entries.size() * 16));
  for (const auto& [time, offset] : entries) {
    w.U64(time);
    w.U64(offset);
  }
  w.EndRecord(at);
}

void AppendChunkIndex(Bytes& out, const ChunkIndex& c) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kChunkIndex);
  w.U64(c.message_start_time_ns);
  w.U64(c.message_end_time_ns);
  w.U64(c.chunk_start_offset);
  w.U64(c.chunk_length);
  w.U16U64Map(c.message_index_offsets);
  w.U64(c.message_index_length);
  w.Str(c.compression);
  w.U64(c.compressed_size);
  w.U64(c.uncompressed_size);
  w.EndRecord(at);
}

void AppendAttachment(Bytes& out, const Attachment& a) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kAttachment);
  const std::size_t fields = w.Size();
  w.U64(a.log_time_ns);
  w.U64(a.create_time_ns);
  w.Str(a.name);
  w.Str(a.media_type);
  w.U64(a.data.size());
  w.Raw(a.data.data(), a.data.size());
  // The CRC covers the record's content from log_time up to the end of data.
  w.U32(ComputeCrc32(out.data() + fields, out.size() - fields));
  w.EndRecord(at);
}

void AppendAttachmentIndex(Bytes& out, const AttachmentIndex& a) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kAttachmentIndex);
  w.U64(a.offset);
  w.U64(a.length);
  w.U64(a.log_time_ns);
  w.U64(a.create_time_ns);
  w.U64(a.data_size);
  w.Str(a.name);
  w.Str(a.media_type);
  w.EndRecord(at);
}

void AppendStatistics(Bytes& out, const Statistics& s) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kStatistics);
  w.U64(s.message_count);
  w.U16(s.schema_count);
  w.U32(s.channel_count);
  w.U32(s.attachment_count);
  w.U32(s.metadata_count);
  w.U32(s.chunk_count);
  w.U64(s.message_start_time_ns);
  w.U64(s.message_end_time_ns);
  w.U16U64Map(s.channel_message_counts);
  w.EndRecord(at);
}

void AppendMetadata(Bytes& out, const Metadata& m) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kMetadata);
  w.Str(m.name);
  w.StrMap(m.metadata);
  w.EndRecord(at);
}

void AppendMetadataIndex(Bytes& out, const MetadataIndex& m) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kMetadataIndex);
  w.U64(m.offset);
  w.U64(m.length);
  w.Str(m.name);
  w.EndRecord(at);
}

void AppendSummaryOffset(Bytes& out, const SummaryOffset& s) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kSummaryOffset);
  w.U8(s.group_opcode);
  w.U64(s.group_start);
  w.U64(s.group_length);
  w.EndRecord(at);
}

void AppendDataEnd(Bytes& out, std::uint32_t data_section_crc) {
  ByteWriter w(out);
  const std::size_t at = w.BeginRecord(Opcode::kDataEnd);
  w.U32(data_section_crc);
  w.EndRecord(at);
}

void AppendFooterPrefix(Bytes& out, const Footer& f) {
  ByteWriter w(out);
  w.U8(static_cast<std::uint8_t>(Opcode::kFooter));
  w.U64(8 + 8 + 4);
  w.U64(f.summary_start);
  w.U64(f.summary_offset_start);
}

Header ParseHeader(ByteReader& r) {
  Header h;
  h.profile = r.Str("Header profile");
  h.library = r.Str("Header library");
  return h;
}

Schema ParseSchema(ByteReader& r) {
  Schema s;
  s.id = r.U16("Schema id");
  s.name = r.Str("Schema name");
  s.encoding = r.Str("Schema encoding");
  s.data = r.Bytes32("Schema data");
  return s;
}

Channel ParseChannel(ByteReader& r) {
  Channel c;
  c.id = r.U16("Channel id");
  c.schema_id = r.U16("Channel schema_id");
  c.topic = r.Str("Channel topic");
  c.message_encoding = r.Str("Channel message_encoding");
  c.metadata = r.StrMap("Channel metadata");
  return c;
}

Message ParseMessage(ByteReader& r) {
  Message m;
  m.channel_id = r.U16("Message channel_id");
  m.sequence = r.U32("Message sequence");
  m.log_time_ns = r.U64("Message log_time");
  m.publish_time_ns = r.U64("Message publish_time");
  const std::size_t n = r.Remaining();
  const std::uint8_t* p = r.Take(n, "Message data");
  m.data.assign(p, p + n);
  return m;
}

ChunkView ParseChunk(ByteReader& r) {
  ChunkView c;
  c.message_start_time_ns = r.U64("Chunk message_start_time");
  c.message_end_time_ns = r.U64("Chunk message_end_time");
  c.uncompressed_size = r.U64("Chunk uncompressed_size");
  c.uncompressed_crc = r.U32("Chunk uncompressed_crc");
  c.compression = r.Str("Chunk compression");
  c.records_size = r.U64("Chunk records length");
  c.records_offset = r.FileOffset();
  c.records = r.Take(c.records_size, "Chunk records");
  return c;
}

Attachment ParseAttachment(ByteReader& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc) {
  Attachment a;
  a.log_time_ns = r.U64("Attachment log_time");
  a.create_time_ns = r.U64("Attachment create_time");
  a.name = r.Str("Attachment name");
  a.media_type = r.Str("Attachment media_type");
  const std::uint64_t n = r.U64("Attachment data length");
  const std::uint8_t* p = r.Take(n, "Attachment data");
  a.data.assign(p, p + n);
  // Every field from log_time to the end of data: 8 + 8 + 4 + name + 4 + type + 8 + data.
  const std::size_t covered = 8 + 8 + 4 + a.name.size() + 4 + a.media_type.size() + 8 + n;
  computed_crc = ComputeCrc32(p + n - covered, covered);
  stored_crc = r.U32("Attachment crc");
  return a;
}

Metadata ParseMetadata(ByteReader& r) {
  Metadata m;
  m.name = r.Str("Metadata name");
  m.metadata = r.StrMap("Metadata metadata");
  return m;
}

Statistics ParseStatistics(ByteReader& r) {
  Statistics s;
  s.message_count = r.U64("Statistics message_count");
  s.schema_count = r.U16("Statistics schema_count");
  s.channel_count = r.U32("Statistics channel_count");
  s.attachment_count = r.U32("Statistics attachment_count");
  s.metadata_count = r.U32("Statistics metadata_count");
  s.chunk_count = r.U32("Statistics chunk_count");
  s.message_start_time_ns = r.U64("Statistics message_start_time");
  s.message_end_time_ns = r.U64("Statistics message_end_time");
  s.channel_message_counts = r.U16U64Map("Statistics channel_message_counts");
  return s;
}

ChunkIndex ParseChunkIndex(ByteReader& r) {
  ChunkIndex c;
  c.message_start_time_ns = r.U64("Chunk Index message_start_time");
  c.message_end_time_ns = r.U64("Chunk Index message_end_time");
  c.chunk_start_offset = r.U64("Chunk Index chunk_start_offset");
  c.chunk_length = r.U64("Chunk Index chunk_length");
  c.message_index_offsets = r.U16U64Map("Chunk Index message_index_offsets");
  c.message_index_length = r.U64("Chunk Index message_index_length");
  c.compression = r.Str("Chunk Index compression");
  c.compressed_size = r.U64("Chunk Index compressed_size");
  c.uncompressed_size = r.U64("Chunk Index uncompressed_size");
  return c;
}

AttachmentIndex ParseAttachmentIndex(ByteReader& r) {
  AttachmentIndex a;
  a.offset = r.U64("Attachment Index offset");
  a.length = r.U64("Attachment Index length");
  a.log_time_ns = r.U64("Attachment Index log_time");
  a.create_time_ns = r.U64("Attachment Index create_time");
  a.data_size = r.U64("Attachment Index data_size");
  a.name = r.Str("Attachment Index name");
  a.media_type = r.Str("Attachment Index media_type");
  return a;
}

MetadataIndex ParseMetadataIndex(ByteReader& r) {
  MetadataIndex m;
  m.offset = r.U64("Metadata Index offset");
  m.length = r.U64("Metadata Index length");
  m.name = r.Str("Metadata Index name");
  return m;
}

Footer ParseFooter(ByteReader& r) {
  Footer f;
  f.summary_start = r.U64("Footer summary_start");
  f.summary_offset_start = r.U64("Footer summary_offset_start");
  f.summary_crc = r.U32("Footer summary_crc");
  return f;
}

}  // namespace detail
}  // namespace derivlab::mcap
