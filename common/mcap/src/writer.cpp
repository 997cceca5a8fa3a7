// The MCAP writer. Every byte goes through Put(), which keeps the file position (for the
// indexes) and the running CRC (of the data section, then of the summary).
#include "derivlab/mcap/writer.h"

#include <zstd.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "derivlab/version.h"
#include "records_io.h"

namespace derivlab::mcap {

/// The records of the chunk being filled, uncompressed, and the index of its messages.
struct Writer::OpenChunk {
  OpenChunk() : cctx(ZSTD_createCCtx()) {
    if (cctx == nullptr) throw std::bad_alloc();
  }
  ~OpenChunk() { ZSTD_freeCCtx(cctx); }
  OpenChunk(const OpenChunk&) = delete;
  OpenChunk& operator=(const OpenChunk&) = delete;

  void Clear() {
    records.clear();
    index.clear();
    message_count = 0;
    start_ns = 0;
    end_ns = 0;
  }

  Bytes records;
  /// channel id -> (log time, offset of the Message record in `records`)
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;
  std::uint64_t message_count = 0;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  ZSTD_CCtx* cctx;
  Bytes compressed;
};

Writer::Writer(const std::filesystem::path& path, WriterOptions options)
    : Writer(std::make_unique<FileSink>(path), std::move(options)) {}

Writer::Writer(std::unique_ptr<Sink> sink, WriterOptions options)
    : sink_(std::move(sink)), options_(std::move(options)), chunk_(std::make_unique<OpenChunk>()) {
  if (options_.chunk_size_bytes == 0) {
    throw std::invalid_argument(sink_->Name() + ": chunk size 0 bytes (must be at least 1)");
  }
  scratch_.assign(kMagic.begin(), kMagic.end());
  detail::AppendHeader(scratch_, Header{options_.profile, std::string("derivlab ") + kVersion});
  Put(scratch_);
}

Writer::~Writer() {
  if (closed_) return;
  try {
    Close();
  } catch (...) {
    // A destructor never throws; Close() reports errors to a caller that asks.
  }
}

void Writer::Put(const Bytes& bytes) {
  sink_->Write(bytes.data(), bytes.size());
  crc_.Update(bytes.data(), bytes.size());
  position_ += bytes.size();
}

void Writer::RequireOpen() const {
  if (closed_) throw std::logic_error(sink_->Name() + ": write after Close()");
}

std::uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding,
                                const std::string& data) {
  RequireOpen();
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument(sink_->Name() + ": more than 65535 schemas");
  }
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_[id] = Schema{id, name, encoding, Bytes(data.begin(), data.end())};
  schema_written_.resize(id + 1u, false);
  return id;
}

std::uint16_t Writer::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                 const std::string& message_encoding, const KeyValues& metadata) {
  RequireOpen();
  if (schema_id != 0 && schemas_.count(schema_id) == 0) {
    throw std::invalid_argument(sink_->Name() + ": channel " + topic + ": unknown schema id " +
                                std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument(sink_->Name() + ": more than 65535 channels");
  }
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  channels_[id] = Channel{id, schema_id, topic, message_encoding, metadata};
  channel_written_.resize(id + 1u, false);
  return id;
}

void Writer::WriteMessage(std::uint16_t channel_id, std::uint32_t sequence,
                          std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                          const std::uint8_t* data, std::size_t size) {
  RequireOpen();
  const auto channel = channels_.find(channel_id);
  if (channel == channels_.end()) {
    throw std::invalid_argument(sink_->Name() + ": message on unknown channel id " +
                                std::to_string(channel_id));
  }
  OpenChunk& c = *chunk_;
  // A chunk spans at most max_chunk_duration_ns of log time (either way: the log time of a
  // late sample may be earlier than the chunk's first).
  if (options_.max_chunk_duration_ns > 0 && c.message_count > 0) {
    const std::uint64_t span = std::max(c.end_ns, log_time_ns) - std::min(c.start_ns, log_time_ns);
    if (span >= options_.max_chunk_duration_ns) WriteChunk();
  }
  // The channel's Schema and Channel records precede its first message, inside the chunk.
  if (!channel_written_[channel_id]) {
    const std::uint16_t schema_id = channel->second.schema_id;
    if (schema_id != 0 && !schema_written_[schema_id]) {
      detail::AppendSchema(c.records, schemas_.at(schema_id));
      schema_written_[schema_id] = true;
    }
    detail::AppendChannel(c.records, channel->second);
    channel_written_[channel_id] = true;
  }
  const Message header{channel_id, sequence, log_time_ns, publish_time_ns, {}};
  c.index[channel_id].emplace_back(log_time_ns, c.records.size());
  detail::AppendMessage(c.records, header, data, size);
  c.start_ns = c.message_count == 0 ? log_time_ns : std::min(c.start_ns, log_time_ns);
  c.end_ns = c.message_count == 0 ? log_time_ns : std::max(c.end_ns, log_time_ns);
  ++c.message_count;

  stats_.message_start_time_ns =
      stats_.message_count == 0 ? log_time_ns : std::min(stats_.message_start_time_ns, log_time_ns);
  stats_.message_end_time_ns =
      stats_.message_count == 0 ? log_time_ns : std::max(stats_.message_end_time_ns, log_time_ns);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (c.records.size() >= options_.chunk_size_bytes) WriteChunk();
}

void Writer::WriteMetadata(const Metadata& metadata) {
  RequireOpen();
  scratch_.clear();
  detail::AppendMetadata(scratch_, metadata);
  metadata_indexes_.push_back(MetadataIndex{position_, scratch_.size(), metadata.name});
  Put(scratch_);
  ++stats_.metadata_count;
}

void Writer::WriteAttachment(const Attachment& attachment) {
  RequireOpen();
  scratch_.clear();
  detail::AppendAttachment(scratch_, attachment);
  attachment_indexes_.push_back(AttachmentIndex{position_, scratch_.size(), attachment.log_time_ns,
                                                attachment.create_time_ns, attachment.data.size(),
                                                attachment.name, attachment.media_type});
  Put(scratch_);
  ++stats_.attachment_count;
}

void Writer::WriteChunk() {
  OpenChunk& c = *chunk_;
  if (c.records.empty()) return;
  detail::ChunkView view;
  view.message_start_time_ns = c.start_ns;
  view.message_end_time_ns = c.end_ns;
  view.uncompressed_size = c.records.size();
  view.uncompressed_crc = ComputeCrc32(c.records.data(), c.records.size());
  if (options_.compression == Compression::kZstd) {
    c.compressed.resize(ZSTD_compressBound(c.records.size()));
    const std::size_t n =
        ZSTD_compressCCtx(c.cctx, c.compressed.data(), c.compressed.size(), c.records.data(),
                          c.records.size(), options_.zstd_level);
    if (ZSTD_isError(n)) {
      throw std::runtime_error(sink_->Name() +
                               ": zstd compression of a chunk failed: " + ZSTD_getErrorName(n));
    }
    view.compression = "zstd";
    view.records = c.compressed.data();
    view.records_size = n;
  } else {
    view.records = c.records.data();
    view.records_size = c.records.size();
  }
  scratch_.clear();
  detail::AppendChunk(scratch_, view);

  ChunkIndex index;
  index.message_start_time_ns = view.message_start_time_ns;
  index.message_end_time_ns = view.message_end_time_ns;
  index.chunk_start_offset = position_;
  index.chunk_length = scratch_.size();
  index.compression = view.compression;
  index.compressed_size = view.records_size;
  index.uncompressed_size = view.uncompressed_size;
  Put(scratch_);
  WriteMessageIndexes(index);
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  c.Clear();
}

void Writer::WriteMessageIndexes(ChunkIndex& index) {
  const std::uint64_t start = position_;
  scratch_.clear();
  for (auto& [channel_id, entries] : chunk_->index) {
    // Readers binary-search the index by time: sort it (stable: equal times keep file order).
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    index.message_index_offsets[channel_id] = start + scratch_.size();
    detail::AppendMessageIndex(scratch_, channel_id, entries);
  }
  index.message_index_length = scratch_.size();
  Put(scratch_);
}

void Writer::Flush() {
  RequireOpen();
  WriteChunk();
  sink_->Flush();
}

void Writer::Close() {
  if (closed_) return;
  closed_ = true;  // a failed Close() is not retried by the destructor
  WriteChunk();
  scratch_.clear();
  detail::AppendDataEnd(scratch_, crc_.Value());
  Put(scratch_);
  WriteSummary();
  sink_->Close();
}

void Writer::WriteSummary() {
  const std::uint64_t summary_start = position_;
  crc_.Reset();
  std::vector<detail::SummaryOffset> groups;
  // Writes one group of summary records (all of one opcode) and remembers where it is.
  auto group = [&](Opcode op, auto&& append_all) {
    scratch_.clear();
    append_all();
    if (scratch_.empty()) return;
    groups.push_back({static_cast<std::uint8_t>(op), position_, scratch_.size()});
    Put(scratch_);
  };
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  group(Opcode::kSchema, [&] {
    for (const auto& [id, s] : schemas_) detail::AppendSchema(scratch_, s);
  });
  group(Opcode::kChannel, [&] {
    for (const auto& [id, c] : channels_) detail::AppendChannel(scratch_, c);
  });
  group(Opcode::kStatistics, [&] { detail::AppendStatistics(scratch_, stats_); });
  group(Opcode::kMetadataIndex, [&] {
    for (const auto& m : metadata_indexes_) detail::AppendMetadataIndex(scratch_, m);
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const auto& a : attachment_indexes_) detail::AppendAttachmentIndex(scratch_, a);
  });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& c : chunk_indexes_) detail::AppendChunkIndex(scratch_, c);
  });

  const std::uint64_t summary_offset_start = position_;
  scratch_.clear();
  for (const auto& g : groups) detail::AppendSummaryOffset(scratch_, g);
  // The summary CRC covers the summary, the Summary Offset records and the Footer up to its
  // summary_crc field.
  detail::AppendFooterPrefix(scratch_, {summary_start, summary_offset_start, 0});
  Put(scratch_);
  scratch_.clear();
  detail::ByteWriter w(scratch_);
  w.U32(crc_.Value());
  w.Raw(kMagic.data(), kMagic.size());
  Put(scratch_);
}

}  // namespace derivlab::mcap
