// Writes the MCAP file the reference TypeScript reader checks (node/check.mjs): zstd chunks,
// three CDR channels of one omgidl schema, metadata and an attachment; and beside it a JSON of
// what was written (counts per topic, every message's fields) for the check to compare with.
//   derivlab_mcap_reference_sample OUT.mcap OUT.json
// With --check, reads a copy of that file written by the reference TypeScript writer
// (node/rewrite.mjs) with derivlab's reader and compares every message with what was written.
//   derivlab_mcap_reference_sample --check COPY.mcap
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "derivlab/mcap/reader.h"
#include "derivlab/mcap/writer.h"
#include "sample_type.h"

namespace {

using derivlab::mcap::testing::Reading;

nlohmann::json ToJson(const Reading& r) {
  nlohmann::json window = nlohmann::json::array();
  for (double v : r.window) window.push_back(v);
  return {{"seq", r.seq},
          {"stamp_ns", std::to_string(r.stamp_ns)},  // int64: a string, exact in JavaScript
          {"value", r.value},
          {"gain", static_cast<double>(r.gain)},
          {"valid", r.valid},
          {"label", r.label},
          {"window", window},
          {"code", r.code},
          {"flags", r.flags}};
}

int Run(const std::string& mcap_path, const std::string& json_path) {
  namespace mcap = derivlab::mcap;
  mcap::WriterOptions options;
  options.chunk_size_bytes = 16 * 1024;  // several chunks
  options.max_chunk_duration_ns = 1'000'000'000ULL;
  mcap::Writer w(mcap_path, options);
  const std::uint16_t schema =
      w.AddSchema(mcap::testing::kReadingName, "omgidl", mcap::testing::kReadingIdl);
  const char* topics[] = {"/lab/plant/state", "/lab/estimator/fast", "/lab/estimator/slow"};
  const int rounds[] = {600, 600, 150};  // the slow channel publishes every 4th round
  std::uint16_t ids[3];
  for (int c = 0; c < 3; ++c) ids[c] = w.AddChannel(schema, topics[c], "cdr");

  nlohmann::json expected;
  expected["schema_name"] = mcap::testing::kReadingName;
  const mcap::Metadata run{"run", {{"run_id", "reference-check"}, {"scenario", "chen-ab"}}};
  w.WriteMetadata(run);
  expected["metadata"].push_back({{"name", run.name}, {"metadata", run.metadata}});

  const std::uint64_t t0 = 1'700'000'000'000'000'000ULL;
  for (int i = 0; i < rounds[0]; ++i) {
    const std::uint64_t t = t0 + static_cast<std::uint64_t>(i) * 5'000'000ULL;  // 200 Hz
    for (int c = 0; c < 3; ++c) {
      if (c == 2 && i % 4 != 0) continue;
      const auto seq = static_cast<std::uint32_t>(c == 2 ? i / 4 : i);
      const Reading r = mcap::testing::MakeReading(c + 1, seq);
      const auto bytes = mcap::testing::EncodeReading(r);
      const std::uint64_t log = t + static_cast<std::uint64_t>(c);
      w.WriteMessage(ids[c], seq, log, t, bytes.data(), bytes.size());
      expected["messages"].push_back({{"topic", topics[c]},
                                      {"sequence", seq},
                                      {"log_time", std::to_string(log)},
                                      {"publish_time", std::to_string(t)},
                                      {"fields", ToJson(r)}});
    }
    if (i == 300) {
      const std::string text = "plant { model: CHEN }\n";
      w.WriteAttachment({t, t0, "chen-ab.textproto", "text/plain", {text.begin(), text.end()}});
      expected["attachments"].push_back(
          {{"name", "chen-ab.textproto"}, {"media_type", "text/plain"}, {"text", text}});
    }
  }
  for (int c = 0; c < 3; ++c) expected["counts"][topics[c]] = rounds[c];
  expected["message_count"] = rounds[0] + rounds[1] + rounds[2];
  w.Close();
  expected["chunk_count"] = w.statistics().chunk_count;

  std::ofstream out(json_path);
  out << expected.dump(1) << "\n";
  if (!out) {
    std::fprintf(stderr, "error: %s: cannot write\n", json_path.c_str());
    return 1;
  }
  return 0;
}

// The topics of Run() and the channel index MakeReading was called with for each.
int ChannelOfTopic(const std::string& topic) {
  const char* topics[] = {"/lab/plant/state", "/lab/estimator/fast", "/lab/estimator/slow"};
  for (int c = 0; c < 3; ++c) {
    if (topic == topics[c]) return c + 1;
  }
  return 0;
}

// Reads `path` (the reference writer's copy of Run()'s file) and compares every message with
// the Reading it was made from; prints each difference, returns 1 if there is any.
int Check(const std::string& path) {
  namespace mcap = derivlab::mcap;
  const mcap::Recording r = mcap::ReadFile(path);
  int differences = 0;
  const auto differ = [&](const std::string& what) {
    if (++differences <= 20) std::fprintf(stderr, "%s: %s\n", path.c_str(), what.c_str());
  };
  for (const auto& p : r.problems) differ(r.Describe(p));
  if (!r.summary_intact) differ("no intact summary");
  if (r.header.library != "@mcap/core McapWriter") differ("library " + r.header.library);
  const std::uint64_t want[] = {0, 600, 600, 150};
  std::uint64_t got[4] = {0, 0, 0, 0};
  for (const mcap::Message* m : r.MessagesInLogTimeOrder()) {
    const mcap::Channel* channel = r.ChannelOf(*m);
    const int c = channel ? ChannelOfTopic(channel->topic) : 0;
    const mcap::Schema* schema = channel ? r.SchemaOf(*channel) : nullptr;
    if (c == 0 || schema == nullptr || schema->encoding != "omgidl") {
      differ("message on an unknown channel or schema");
      continue;
    }
    ++got[c];
    const Reading w = mcap::testing::MakeReading(c, m->sequence);
    const Reading g = mcap::testing::DecodeReading(m->data);
    const bool same = g.seq == w.seq && g.stamp_ns == w.stamp_ns && g.value == w.value &&
                      g.gain == w.gain && g.valid == w.valid && g.label == w.label &&
                      g.window == w.window && g.code == w.code && g.flags == w.flags;
    if (!same) differ(channel->topic + " sequence " + std::to_string(m->sequence) + " differs");
  }
  for (int c = 1; c <= 3; ++c) {
    if (got[c] != want[c]) {
      differ("channel " + std::to_string(c) + ": " + std::to_string(got[c]) + " messages, " +
             std::to_string(want[c]) + " written");
    }
  }
  if (r.metadata.size() != 1 || r.metadata[0].metadata.at("run_id") != "reference-check") {
    differ("the metadata record differs");
  }
  if (r.attachments.size() != 1 || r.attachments[0].name != "chen-ab.textproto") {
    differ("the attachment differs");
  }
  if (differences > 0) return 1;
  std::printf("%s: derivlab's reader: %zu messages on %zu channels in %u chunks, every one equal "
              "to what was written\n",
              path.c_str(), r.messages.size(), r.channels.size(), r.chunks_read);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT.mcap OUT.json | --check COPY.mcap\n", argv[0]);
    return 2;
  }
  try {
    if (std::string(argv[1]) == "--check") return Check(argv[2]);
    return Run(argv[1], argv[2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
