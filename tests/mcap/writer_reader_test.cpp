// derivlab/mcap/writer.h, reader.h and sink.h: what is written reads back; a damaged file yields
// every complete chunk before the damage and a problem that names the offset.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"
#include "derivlab/version.h"
#include "sample_type.h"

namespace derivlab::mcap {
namespace {

namespace fs = std::filesystem;
using testing::EncodeReading;
using testing::MakeReading;

fs::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "-" + info->name();
  std::replace(name.begin(), name.end(), '/', '_');
  const fs::path dir =
      fs::temp_directory_path() / ("derivlab-mcap-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Bytes Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void Spill(const fs::path& p, const Bytes& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// What a test wrote, to compare with what is read.
struct Written {
  std::vector<Message> messages;
  std::vector<Metadata> metadata;
  std::vector<Attachment> attachments;
};

constexpr std::uint64_t kT0Ns = 1'700'000'000'000'000'000ULL;

/// Three channels (two CDR channels of one omgidl schema, one JSON channel without schema),
/// `n` rounds of one message each 10 ms apart, two Metadata records and one attachment.
Written WriteSample(Writer& w, int n) {
  Written out;
  const std::uint16_t schema = w.AddSchema(testing::kReadingName, "omgidl", testing::kReadingIdl);
  const std::uint16_t a = w.AddChannel(schema, "/lab/plant/state", "cdr", {{"qos", "reliable"}});
  const std::uint16_t b = w.AddChannel(schema, "/lab/estimator/estimate", "cdr");
  const std::uint16_t c = w.AddChannel(0, "/lab/events", "json");
  out.metadata.push_back({"run", {{"run_id", "r-17"}, {"config", "chen-ab.textproto"}}});
  w.WriteMetadata(out.metadata.back());
  for (int i = 0; i < n; ++i) {
    const std::uint64_t t = kT0Ns + static_cast<std::uint64_t>(i) * 10'000'000ULL;
    const auto ui = static_cast<std::uint32_t>(i);
    out.messages.push_back({a, ui, t, t - 1000, EncodeReading(MakeReading(1, ui))});
    out.messages.push_back({b, ui * 2, t + 5, t, EncodeReading(MakeReading(2, ui))});
    if (i % 10 == 0) {
      const std::string json = "{\"round\":" + std::to_string(i) + "}";
      out.messages.push_back({c, ui / 10, t + 7, t + 7, Bytes(json.begin(), json.end())});
    }
    for (std::size_t k = out.messages.size() - (i % 10 == 0 ? 3 : 2); k < out.messages.size();
         ++k) {
      w.WriteMessage(out.messages[k]);
    }
    if (i == n / 2) {
      const std::string text = "plant:\n  model: chen\n";
      out.attachments.push_back(
          {t, kT0Ns - 5, "chen-ab.textproto", "text/plain", Bytes(text.begin(), text.end())});
      w.WriteAttachment(out.attachments.back());
    }
  }
  out.metadata.push_back({"versions", {{"derivlab", kVersion}}});
  w.WriteMetadata(out.metadata.back());
  return out;
}

void ExpectSameMessage(const Message& got, const Message& want) {
  EXPECT_EQ(got.channel_id, want.channel_id);
  EXPECT_EQ(got.sequence, want.sequence);
  EXPECT_EQ(got.log_time_ns, want.log_time_ns);
  EXPECT_EQ(got.publish_time_ns, want.publish_time_ns);
  EXPECT_EQ(got.data, want.data);
}

/// The number of written messages whose log time is at most `t` (the sample's times grow).
std::size_t MessagesUpTo(const Written& w, std::uint64_t t) {
  return static_cast<std::size_t>(std::count_if(
      w.messages.begin(), w.messages.end(), [&](const Message& m) { return m.log_time_ns <= t; }));
}

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, EverythingWrittenReadsBackWithItsIndexesAndStatistics) {
  const fs::path file = TempDir() / "run.mcap";
  WriterOptions options;
  options.compression = GetParam();
  options.chunk_size_bytes = 8 * 1024;  // several chunks
  Writer w(file, options);
  const Written written = WriteSample(w, 400);
  w.Close();

  const Recording r = ReadFile(file);
  for (const Problem& p : r.problems) ADD_FAILURE() << r.Describe(p);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.data_end_found);
  EXPECT_TRUE(r.summary_intact);
  EXPECT_EQ(r.header.profile, "");
  EXPECT_EQ(r.header.library, std::string("derivlab ") + kVersion);

  ASSERT_EQ(r.schemas.size(), 1u);
  EXPECT_EQ(r.schemas.at(1).name, testing::kReadingName);
  EXPECT_EQ(r.schemas.at(1).encoding, "omgidl");
  EXPECT_EQ(std::string(r.schemas.at(1).data.begin(), r.schemas.at(1).data.end()),
            testing::kReadingIdl);
  ASSERT_EQ(r.channels.size(), 3u);
  EXPECT_EQ(r.channels.at(1).topic, "/lab/plant/state");
  EXPECT_EQ(r.channels.at(1).message_encoding, "cdr");
  EXPECT_EQ(r.channels.at(1).metadata, (KeyValues{{"qos", "reliable"}}));
  EXPECT_EQ(r.channels.at(3).schema_id, 0);
  EXPECT_EQ(r.SchemaOf(r.channels.at(3)), nullptr);
  EXPECT_EQ(r.SchemaOf(r.channels.at(2))->name, testing::kReadingName);

  ASSERT_EQ(r.messages.size(), written.messages.size());
  for (std::size_t i = 0; i < r.messages.size(); ++i) {
    SCOPED_TRACE("message " + std::to_string(i));
    ExpectSameMessage(r.messages[i], written.messages[i]);
  }
  const auto ordered = r.MessagesInLogTimeOrder();
  EXPECT_TRUE(std::is_sorted(
      ordered.begin(), ordered.end(),
      [](const Message* x, const Message* y) { return x->log_time_ns < y->log_time_ns; }));
  EXPECT_EQ(testing::DecodeReading(r.messages[1].data).label, MakeReading(2, 0).label);

  ASSERT_EQ(r.metadata.size(), 2u);
  EXPECT_EQ(r.metadata[0].name, "run");
  EXPECT_EQ(r.metadata[0].metadata, written.metadata[0].metadata);
  EXPECT_EQ(r.metadata[1].metadata, written.metadata[1].metadata);
  ASSERT_EQ(r.attachments.size(), 1u);
  EXPECT_EQ(r.attachments[0].name, "chen-ab.textproto");
  EXPECT_EQ(r.attachments[0].media_type, "text/plain");
  EXPECT_EQ(r.attachments[0].data, written.attachments[0].data);
  EXPECT_EQ(r.attachments[0].create_time_ns, kT0Ns - 5);

  // The summary's Statistics count what was written (the reader also checks them against the
  // data section: a mismatch would be a problem).
  const Statistics& s = r.statistics;
  EXPECT_EQ(s.message_count, written.messages.size());
  EXPECT_EQ(s.schema_count, 1);
  EXPECT_EQ(s.channel_count, 3u);
  EXPECT_EQ(s.attachment_count, 1u);
  EXPECT_EQ(s.metadata_count, 2u);
  EXPECT_GT(s.chunk_count, 3u);
  EXPECT_EQ(s.chunk_count, r.chunk_indexes.size());
  EXPECT_EQ(s.message_start_time_ns, kT0Ns);
  EXPECT_EQ(s.message_end_time_ns, kT0Ns + 399 * 10'000'000ULL + 5);
  EXPECT_EQ(s.channel_message_counts,
            (std::map<std::uint16_t, std::uint64_t>{{1, 400}, {2, 400}, {3, 40}}));
  EXPECT_EQ(w.statistics().message_count, s.message_count);
  ASSERT_TRUE(r.summary_statistics.has_value());
  EXPECT_EQ(r.summary_statistics->message_count, s.message_count);
  EXPECT_EQ(r.summary_statistics->channel_message_counts, s.channel_message_counts);
  EXPECT_EQ(r.summary_statistics->chunk_count, s.chunk_count);

  // Each index points at its record.
  const Bytes bytes = Slurp(file);
  const std::string compression = GetParam() == Compression::kZstd ? "zstd" : "";
  std::uint64_t previous_end = 0;
  for (const ChunkIndex& c : r.chunk_indexes) {
    EXPECT_EQ(bytes.at(c.chunk_start_offset), static_cast<std::uint8_t>(Opcode::kChunk));
    EXPECT_EQ(c.compression, compression);
    EXPECT_LE(c.message_start_time_ns, c.message_end_time_ns);
    EXPECT_GE(c.message_start_time_ns, previous_end);
    previous_end = c.message_end_time_ns;
    EXPECT_FALSE(c.message_index_offsets.empty());
    for (const auto& [channel, offset] : c.message_index_offsets) {
      EXPECT_EQ(bytes.at(offset), static_cast<std::uint8_t>(Opcode::kMessageIndex));
      EXPECT_GE(offset, c.chunk_start_offset + c.chunk_length);
    }
  }
  ASSERT_EQ(r.metadata_indexes.size(), 2u);
  EXPECT_EQ(bytes.at(r.metadata_indexes[1].offset), static_cast<std::uint8_t>(Opcode::kMetadata));
  EXPECT_EQ(r.metadata_indexes[1].name, "versions");
  ASSERT_EQ(r.attachment_indexes.size(), 1u);
  EXPECT_EQ(bytes.at(r.attachment_indexes[0].offset),
            static_cast<std::uint8_t>(Opcode::kAttachment));
  EXPECT_EQ(r.attachment_indexes[0].data_size, written.attachments[0].data.size());
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), bytes.end() - 8));
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& info) {
                           return info.param == Compression::kZstd ? "zstd" : "uncompressed";
                         });

TEST(Writer, ZstdChunksAreSmallerThanStoredOnes) {
  WriterOptions zstd;
  WriterOptions none;
  none.compression = Compression::kNone;
  auto zsink = std::make_unique<MemorySink>();
  auto nsink = std::make_unique<MemorySink>();
  const MemorySink& zbytes = *zsink;
  const MemorySink& nbytes = *nsink;
  {
    Writer wz(std::move(zsink), zstd);
    Writer wn(std::move(nsink), none);
    WriteSample(wz, 300);
    WriteSample(wn, 300);
    wz.Close();
    wn.Close();
    EXPECT_LT(zbytes.bytes().size(), nbytes.bytes().size() / 2);
  }
}

TEST(Writer, AChunkSpansAtMostTheMaximumDurationOfLogTime) {
  WriterOptions options;
  options.max_chunk_duration_ns = 1'000'000'000ULL;
  auto sink = std::make_unique<MemorySink>();
  const MemorySink& out = *sink;
  Writer w(std::move(sink), options);
  const std::uint16_t ch = w.AddChannel(0, "/t", "json");
  const Bytes payload = {'{', '}'};
  for (int i = 0; i < 50; ++i) {  // 100 ms apart: 5 s
    w.WriteMessage(ch, i, kT0Ns + i * 100'000'000ULL, kT0Ns, payload.data(), payload.size());
  }
  w.Close();
  const Recording r = ReadBytes(out.bytes().data(), out.bytes().size(), "memory");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.chunk_indexes.size(), 5u);
  for (const ChunkIndex& c : r.chunk_indexes) {
    EXPECT_LT(c.message_end_time_ns - c.message_start_time_ns, options.max_chunk_duration_ns);
  }
  EXPECT_EQ(r.messages.size(), 50u);
}

TEST(Writer, AMessageOnAnUnknownChannelIsRefusedNamingTheId) {
  Writer w(std::make_unique<MemorySink>());
  const Bytes payload = {1};
  try {
    w.WriteMessage(7, 0, 1, 1, payload.data(), payload.size());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown channel id 7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(w.AddChannel(3, "/t", "cdr"), std::invalid_argument);
}

TEST(Writer, AFullDiskThrowsAnErrorNamingTheFileAndTheErrno) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  Writer w("/dev/full");
  const std::uint16_t ch = w.AddChannel(0, "/t", "json");
  const Bytes payload(100, 'x');
  for (int i = 0; i < 100; ++i) w.WriteMessage(ch, i, i, i, payload.data(), payload.size());
  try {
    w.Flush();
    FAIL() << "no exception";
  } catch (const WriteError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/dev/full"), std::string::npos) << what;
    EXPECT_NE(what.find(std::strerror(ENOSPC)), std::string::npos) << what;
  }
  // Close() reports the same failure; the destructor then stays quiet.
  EXPECT_THROW(w.Close(), WriteError);
}

TEST(Writer, ACreateInAMissingFolderThrowsNamingThePath) {
  const fs::path file = TempDir() / "missing" / "run.mcap";
  try {
    Writer w(file);
    FAIL() << "no exception";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
}

/// A closed zstd file of many chunks, and what was written into it.
struct Damaged {
  fs::path dir;
  fs::path file;
  Written written;
  Bytes bytes;
  std::vector<ChunkIndex> chunks;
};

Damaged MakeFile(Compression compression) {
  Damaged d;
  d.dir = TempDir();
  d.file = d.dir / "run.mcap";
  WriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = 4 * 1024;
  {
    Writer w(d.file, options);
    d.written = WriteSample(w, 300);
  }  // the destructor closes
  d.bytes = Slurp(d.file);
  const Recording r = ReadFile(d.file);
  EXPECT_TRUE(r.ok());
  d.chunks = r.chunk_indexes;
  EXPECT_GE(d.chunks.size(), 4u);
  return d;
}

void ExpectPrefixDelivered(const Recording& r, const Written& w, std::size_t n) {
  ASSERT_EQ(r.messages.size(), n);
  for (std::size_t i = 0; i < n; ++i) ExpectSameMessage(r.messages[i], w.messages[i]);
}

TEST(Reader, AFileCutInTheMiddleOfAChunkYieldsTheChunksBeforeIt) {
  Damaged d = MakeFile(Compression::kZstd);
  const ChunkIndex& cut = d.chunks[2];
  Bytes head(d.bytes.begin(), d.bytes.begin() + cut.chunk_start_offset + cut.chunk_length / 2);
  Spill(d.dir / "cut.mcap", head);

  const Recording r = ReadFile(d.dir / "cut.mcap");
  ExpectPrefixDelivered(r, d.written, MessagesUpTo(d.written, d.chunks[1].message_end_time_ns));
  EXPECT_EQ(r.chunks_read, 2u);
  EXPECT_FALSE(r.summary_intact);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.problems[0].offset, cut.chunk_start_offset);
  EXPECT_EQ(r.Describe(r.problems[0]),
            (d.dir / "cut.mcap").string() + ": offset " + std::to_string(cut.chunk_start_offset) +
                ": Chunk record length " + std::to_string(cut.chunk_length - 9) +
                " runs past the end of the file (size " + std::to_string(head.size()) + ")");
  EXPECT_EQ(r.channels.size(), 3u);  // all channels had a message in the first chunk
  EXPECT_EQ(r.statistics.message_count, r.messages.size());
}

TEST(Reader, AFileTruncatedWhileItIsReadReadsAsACutFile) {
  // A file that another process cuts (and restores) while it is read: each read sees a prefix
  // of it, so yields a prefix of its messages, and the process survives (a mapped file would
  // be killed by SIGBUS on a page past the new end).
  const fs::path dir = TempDir();
  const fs::path file = dir / "run.mcap";
  WriterOptions options;
  options.chunk_size_bytes = 64 * 1024;
  Written written;
  {
    Writer w(file, options);
    written = WriteSample(w, 40000);
  }
  const Bytes bytes = Slurp(file);
  const std::size_t half = bytes.size() / 2;
  std::atomic<bool> done{false};
  std::atomic<int> cuts{0};
  std::thread cutter([&] {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CLOEXEC);
    ASSERT_GE(fd, 0) << std::strerror(errno);
    while (!done.load()) {
      ASSERT_EQ(::ftruncate(fd, static_cast<off_t>(half)), 0) << std::strerror(errno);
      ++cuts;
      ASSERT_EQ(::pwrite(fd, bytes.data() + half, bytes.size() - half, static_cast<off_t>(half)),
                static_cast<ssize_t>(bytes.size() - half));
    }
    ::close(fd);
  });
  int complete = 0;
  for (int i = 0; i < 20 || cuts.load() == 0; ++i) {
    const Recording r = ReadFile(file);
    ASSERT_LE(r.messages.size(), written.messages.size());
    for (std::size_t k = 0; k < r.messages.size(); ++k)
      ExpectSameMessage(r.messages[k], written.messages[k]);
    if (r.ok()) {
      EXPECT_EQ(r.messages.size(), written.messages.size());
      ++complete;
    } else {
      EXPECT_FALSE(r.summary_intact);
    }
  }
  done = true;
  cutter.join();
  EXPECT_GT(cuts.load(), 0);
  RecordProperty("complete_reads", complete);
}

class DamagedFile : public ::testing::TestWithParam<Compression> {};

TEST_P(DamagedFile, AFlippedByteInAChunkIsCaughtAndNamedWithEveryEarlierChunkDelivered) {
  Damaged d = MakeFile(GetParam());
  const ChunkIndex& bad = d.chunks[1];
  d.bytes[bad.chunk_start_offset + bad.chunk_length / 2] ^= 0x10;
  Spill(d.dir / "flipped.mcap", d.bytes);

  const Recording r = ReadFile(d.dir / "flipped.mcap");
  ExpectPrefixDelivered(r, d.written, MessagesUpTo(d.written, d.chunks[0].message_end_time_ns));
  EXPECT_EQ(r.chunks_read, 1u);
  ASSERT_FALSE(r.problems.empty());
  const Problem& p = r.problems[0];
  // The chunk's CRC of its uncompressed records, or zstd itself, names the damage.
  EXPECT_TRUE(p.what.find("chunk CRC") != std::string::npos ||
              p.what.find("zstd") != std::string::npos)
      << r.Describe(p);
  EXPECT_GE(p.offset, bad.chunk_start_offset);
  EXPECT_LT(p.offset, bad.chunk_start_offset + bad.chunk_length);
  // The summary is intact and still lists every chunk of the file.
  EXPECT_TRUE(r.summary_intact);
  EXPECT_EQ(r.chunk_indexes.size(), d.chunks.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, DamagedFile,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& info) {
                           return info.param == Compression::kZstd ? "zstd" : "uncompressed";
                         });

TEST_P(DamagedFile, AFlippedByteAnywhereIsNamedAndNeverCrashes) {
  // Every byte of a derivlab file is covered by a CRC (data section, chunk, attachment,
  // summary) or by the structure (magic, Footer): any flipped byte is a problem. What is
  // delivered before it is what was written.
  Damaged d = MakeFile(GetParam());
  std::uint64_t state = 12345;  // a fixed LCG: the same positions on every run
  for (int k = 0; k < 150; ++k) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const std::size_t at = static_cast<std::size_t>((state >> 33) % d.bytes.size());
    Bytes bytes = d.bytes;
    bytes[at] ^= static_cast<std::uint8_t>(1u << (state % 8));
    const Recording r = ReadBytes(bytes.data(), bytes.size(), "flipped.mcap");
    SCOPED_TRACE("byte " + std::to_string(at));
    EXPECT_FALSE(r.ok());
    ASSERT_LE(r.messages.size(), d.written.messages.size());
    std::size_t same = 0;
    while (same < r.messages.size() && r.messages[same].data == d.written.messages[same].data &&
           r.messages[same].log_time_ns == d.written.messages[same].log_time_ns) {
      ++same;
    }
    EXPECT_EQ(same, r.messages.size());
  }
}

TEST_P(DamagedFile, ACutAnywhereIsNamedAndYieldsAPrefix) {
  Damaged d = MakeFile(GetParam());
  for (std::size_t size = 0; size < d.bytes.size(); size += 1 + size / 7) {
    const Recording r = ReadBytes(d.bytes.data(), size, "cut.mcap");
    SCOPED_TRACE("size " + std::to_string(size));
    ASSERT_FALSE(r.problems.empty());
    EXPECT_LE(r.problems[0].offset, size);
    ASSERT_LE(r.messages.size(), d.written.messages.size());
    for (std::size_t i = 0; i < r.messages.size(); ++i) {
      ASSERT_EQ(r.messages[i].data, d.written.messages[i].data);
    }
  }
}

TEST(Reader, AWrongMagicIsNamedAtOffsetZero) {
  Damaged d = MakeFile(Compression::kZstd);
  d.bytes[1] = 'X';
  Spill(d.dir / "magic.mcap", d.bytes);
  const Recording r = ReadFile(d.dir / "magic.mcap");
  EXPECT_TRUE(r.messages.empty());
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.Describe(r.problems[0]), (d.dir / "magic.mcap").string() +
                                           ": offset 0: magic expected \\x89MCAP0\\r\\n, found "
                                           "\"\\x89XCAP0\\r\\n\"");
}

TEST(Reader, ARecordLengthPastTheEndIsNamedWithTheFileSize) {
  Damaged d = MakeFile(Compression::kZstd);
  const std::uint64_t at = d.chunks[1].chunk_start_offset;
  for (int i = 0; i < 4; ++i) d.bytes[at + 1 + i] = 0xFF;  // length 4294967295
  for (int i = 4; i < 8; ++i) d.bytes[at + 1 + i] = 0x00;
  Spill(d.dir / "length.mcap", d.bytes);
  const Recording r = ReadFile(d.dir / "length.mcap");
  ExpectPrefixDelivered(r, d.written, MessagesUpTo(d.written, d.chunks[0].message_end_time_ns));
  ASSERT_FALSE(r.problems.empty());
  EXPECT_EQ(r.problems[0].offset, at);
  EXPECT_EQ(r.problems[0].what,
            "Chunk record length 4294967295 runs past the end of the file "
            "(size " +
                std::to_string(d.bytes.size()) + ")");
}

TEST(Reader, AFileWithoutSummaryAfterFlushYieldsEveryFlushedMessage) {
  // A writer killed (kill -9) after Flush(): the file holds the flushed chunks and nothing
  // after them. A copy taken while the writer is still open is exactly that file.
  const fs::path dir = TempDir();
  const fs::path file = dir / "live.mcap";
  Writer w(file);
  const Written first = WriteSample(w, 120);
  w.Flush();
  fs::copy_file(file, dir / "killed.mcap");
  const Bytes more = {'{', '}'};
  w.WriteMessage(1, 9999, kT0Ns + 10'000'000'000ULL, kT0Ns, more.data(),
                 more.size());  // not flushed

  const Recording r = ReadFile(dir / "killed.mcap");
  ExpectPrefixDelivered(r, first, first.messages.size());
  EXPECT_EQ(r.metadata.size(), 2u);
  EXPECT_EQ(r.attachments.size(), 1u);
  EXPECT_FALSE(r.data_end_found);
  EXPECT_FALSE(r.summary_intact);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.problems[0].offset, fs::file_size(dir / "killed.mcap"));
  EXPECT_NE(r.problems[0].what.find("without a Data End record"), std::string::npos);
  EXPECT_EQ(r.statistics.channel_message_counts.at(3), 12u);

  w.Close();
  const Recording closed = ReadFile(file);
  EXPECT_TRUE(closed.ok());
  EXPECT_EQ(closed.messages.size(), first.messages.size() + 1);
}

TEST(Reader, ADamagedAttachmentIsCaughtByItsCrc) {
  Damaged d = MakeFile(Compression::kZstd);
  const Recording good = ReadFile(d.file);
  ASSERT_EQ(good.attachment_indexes.size(), 1u);
  const AttachmentIndex& a = good.attachment_indexes[0];
  d.bytes[a.offset + a.length - 8] ^= 0x01;  // inside the data
  Spill(d.dir / "attachment.mcap", d.bytes);
  const Recording r = ReadFile(d.dir / "attachment.mcap");
  ASSERT_FALSE(r.problems.empty());
  EXPECT_EQ(r.problems[0].offset, a.offset);
  EXPECT_NE(r.problems[0].what.find("attachment \"chen-ab.textproto\" CRC"), std::string::npos)
      << r.problems[0].what;
  EXPECT_TRUE(r.attachments.empty());
}

TEST(Reader, ADamagedSummaryIsNotUsedAndEveryMessageIsStillRead) {
  Damaged d = MakeFile(Compression::kZstd);
  d.bytes[d.bytes.size() - 8 - 29 - 40] ^= 0x01;  // a byte of the Summary Offset records
  Spill(d.dir / "summary.mcap", d.bytes);
  const Recording r = ReadFile(d.dir / "summary.mcap");
  EXPECT_EQ(r.messages.size(), d.written.messages.size());
  EXPECT_FALSE(r.summary_intact);
  EXPECT_TRUE(r.chunk_indexes.empty());
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_NE(r.problems[0].what.find("summary CRC"), std::string::npos) << r.problems[0].what;
  EXPECT_EQ(r.problems[0].offset, d.bytes.size() - 8 - 29);
}

TEST(Reader, AMissingFileThrowsNamingIt) {
  const fs::path missing = TempDir() / "missing.mcap";
  try {
    ReadFile(missing);
    FAIL() << "no exception";
  } catch (const ReadError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot open: " + std::strerror(ENOENT));
  }
}

TEST(Reader, ADirectoryIsRefusedNamingIt) {
  const fs::path dir = TempDir();
  try {
    ReadFile(dir);
    FAIL() << "no exception";
  } catch (const ReadError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": cannot read: " + std::strerror(EISDIR));
  }
}

TEST(Reader, MessagesCanBeHandedOutWithoutBeingKept) {
  Damaged d = MakeFile(Compression::kZstd);
  ReadOptions options;
  options.keep_messages = false;
  std::vector<Message> seen;
  options.on_message = [&](const Message& m, const Recording& r) {
    EXPECT_NE(r.ChannelOf(m), nullptr);  // its Channel record came first
    seen.push_back(m);
  };
  const Recording r = ReadFile(d.file, options);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.messages.empty());
  EXPECT_EQ(r.statistics.message_count, d.written.messages.size());
  ASSERT_EQ(seen.size(), d.written.messages.size());
  for (std::size_t i = 0; i < seen.size(); ++i) ExpectSameMessage(seen[i], d.written.messages[i]);
}

TEST(Reader, AnEmptyFileIsAWrongMagic) {
  const Recording r = ReadBytes(nullptr, 0, "empty.mcap");
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.Describe(r.problems[0]),
            "empty.mcap: offset 0: magic expected \\x89MCAP0\\r\\n, found \"\" (file size 0)");
}

}  // namespace
}  // namespace derivlab::mcap
