// `derivlab inspect` as a user runs it: the listing of a sound file (text and --json), a
// damaged file still listing its complete chunks with exit 1, a missing file, a bad flag.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../cli/run_derivlab.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"
#include "derivlab/version.h"
#include "sample_type.h"

namespace derivlab::mcap {
namespace {

namespace fs = std::filesystem;

using cli_test::Derivlab;
using cli_test::RunResult;
using cli_test::Slurp;
using cli_test::TempDir;

/// Two CDR channels (300 and 100 messages, 10 ms apart), metadata, an attachment; small chunks.
fs::path WriteRun(const std::string& name) {
  const fs::path file = TempDir() / name;
  WriterOptions options;
  options.chunk_size_bytes = 4096;
  Writer w(file, options);
  const auto schema = w.AddSchema(testing::kReadingName, "omgidl", testing::kReadingIdl);
  const auto a = w.AddChannel(schema, "/lab/plant/state", "cdr");
  const auto b = w.AddChannel(schema, "/lab/estimator/slow", "cdr");
  w.WriteMetadata({"run", {{"run_id", "r-1"}, {"scenario", "chen-ab"}}});
  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (std::uint32_t i = 0; i < 300; ++i) {
    const auto t = t0 + i * 10'000'000ULL;
    const auto x = testing::EncodeReading(testing::MakeReading(1, i));
    w.WriteMessage(a, i, t, t, x.data(), x.size());
    if (i % 3 == 0) w.WriteMessage(b, i / 3, t + 1, t, x.data(), x.size());
  }
  const std::string text = "model: chen\n";
  w.WriteAttachment({t0, 0, "config.textproto", "text/plain", {text.begin(), text.end()}});
  w.Close();
  return file;
}

TEST(Inspect, ListsTheChannelsMetadataAndAttachmentsOfASoundFile) {
  const fs::path file = WriteRun("sound.mcap");
  const RunResult r = Derivlab("inspect '" + file.string() + "'");
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find(std::string("library:     derivlab ") + kVersion), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("duration:    2.990 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("messages:    400 in "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/lab/plant/state"), std::string::npos);
  EXPECT_NE(r.out.find("derivlab::test::Reading"), std::string::npos);
  EXPECT_NE(r.out.find("  run: run_id, scenario"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("config.textproto (text/plain, 12 bytes)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problems:    none"), std::string::npos);
}

TEST(Inspect, JsonHasEveryChannelWithItsCounts) {
  const fs::path file = WriteRun("json.mcap");
  const RunResult r = Derivlab("inspect --json '" + file.string() + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["file"], file.string());
  EXPECT_EQ(j["library"], std::string("derivlab ") + kVersion);
  EXPECT_EQ(j["messages"], 400);
  EXPECT_EQ(j["start_ns"], 1'700'000'000'000'000'000ULL);
  EXPECT_EQ(j["end_ns"], 1'700'000'000'000'000'000ULL + 299 * 10'000'000ULL);
  EXPECT_GT(j["chunks"].get<int>(), 3);
  ASSERT_EQ(j["channels"].size(), 2u);
  EXPECT_EQ(j["channels"][0]["id"], 1);
  EXPECT_EQ(j["channels"][0]["topic"], "/lab/plant/state");
  EXPECT_EQ(j["channels"][0]["schema_name"], testing::kReadingName);
  EXPECT_EQ(j["channels"][0]["schema_encoding"], "omgidl");
  EXPECT_EQ(j["channels"][0]["message_encoding"], "cdr");
  EXPECT_EQ(j["channels"][0]["messages"], 300);
  EXPECT_EQ(j["channels"][1]["messages"], 100);
  EXPECT_EQ(j["metadata"][0]["name"], "run");
  EXPECT_EQ(j["metadata"][0]["metadata"]["scenario"], "chen-ab");
  EXPECT_EQ(j["attachments"][0]["name"], "config.textproto");
  EXPECT_TRUE(j["problems"].empty());
}

TEST(Inspect, ADamagedFileListsItsCompleteChunksAndExitsOneNamingTheOffset) {
  const fs::path file = WriteRun("whole.mcap");
  const Recording whole = ReadFile(file);
  ASSERT_GE(whole.chunk_indexes.size(), 3u);
  const ChunkIndex& cut = whole.chunk_indexes[2];
  const std::string bytes = Slurp(file).substr(0, cut.chunk_start_offset + 20);
  const fs::path damaged = TempDir() / "cut.mcap";
  std::ofstream(damaged, std::ios::binary) << bytes;

  const RunResult r = Derivlab("inspect --json '" + damaged.string() + "'");
  EXPECT_EQ(r.rc, 1);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["chunks"], 2);
  EXPECT_GT(j["messages"].get<int>(), 0);
  EXPECT_LT(j["messages"].get<int>(), 400);
  ASSERT_EQ(j["problems"].size(), 1u);
  const std::string where = damaged.string() + ": offset " +
                            std::to_string(cut.chunk_start_offset) + ": Chunk record length";
  EXPECT_EQ(j["problems"][0].get<std::string>().rfind(where, 0), 0u) << j["problems"][0];

  const RunResult text = Derivlab("inspect '" + damaged.string() + "'");
  EXPECT_EQ(text.rc, 1);
  EXPECT_NE(text.out.find("/lab/plant/state"), std::string::npos);
  EXPECT_NE(text.err.find("error: " + where), std::string::npos) << text.err;
}

TEST(Inspect, ADamagedChunkIsNamedAndTheSummarysCountsAreShownBesideWhatWasRead) {
  const fs::path file = WriteRun("flip.mcap");
  const Recording whole = ReadFile(file);
  ASSERT_GE(whole.chunk_indexes.size(), 3u);
  const ChunkIndex& bad = whole.chunk_indexes[1];
  std::string bytes = Slurp(file);
  bytes[bad.chunk_start_offset + bad.chunk_length / 2] ^= 0x20;
  const fs::path damaged = TempDir() / "flipped.mcap";
  std::ofstream(damaged, std::ios::binary) << bytes;

  const RunResult r = Derivlab("inspect --json '" + damaged.string() + "'");
  EXPECT_EQ(r.rc, 1);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["chunks"], 1);
  EXPECT_EQ(j["summary"]["messages"], 400);
  EXPECT_EQ(j["summary"]["chunks"], whole.chunk_indexes.size());
  ASSERT_EQ(j["problems"].size(), 1u);
  EXPECT_EQ(j["problems"][0].get<std::string>().rfind(
                damaged.string() + ": offset " + std::to_string(bad.chunk_start_offset) + ": ", 0),
            0u)
      << j["problems"][0];

  const RunResult text = Derivlab("inspect '" + damaged.string() + "'");
  EXPECT_EQ(text.rc, 1);
  EXPECT_NE(text.out.find("(the summary lists 400 in " +
                          std::to_string(whole.chunk_indexes.size()) + ")"),
            std::string::npos)
      << text.out;
}

TEST(Inspect, AMissingFileIsNamedAndExitsOne) {
  const RunResult r = Derivlab("inspect '" + (TempDir() / "nope.mcap").string() + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("nope.mcap: cannot open: No such file or directory"), std::string::npos)
      << r.err;
}

TEST(Inspect, AFileThatIsNotMcapIsNamedAtOffsetZero) {
  const fs::path file = TempDir() / "notes.mcap";
  std::ofstream(file) << "hello, not a recording\n";
  const RunResult r = Derivlab("inspect '" + file.string() + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find(file.string() + ": offset 0: magic expected \\x89MCAP0\\r\\n"),
            std::string::npos)
      << r.err;
}

TEST(Inspect, ABadFlagExitsTwo) {
  const RunResult r = Derivlab("inspect --colour x.mcap");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--colour"), std::string::npos) << r.err;
  EXPECT_EQ(Derivlab("inspect").rc, 2);
}

}  // namespace
}  // namespace derivlab::mcap
