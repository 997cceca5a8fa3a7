// derivlab inspect RUN.mcap [--json]: what an MCAP recording holds (mcap::ReadFile does the
// reading and the checking): its writer, its time span, per channel the topic, schema, encodings
// and message count, the metadata and attachments, and every problem found. Exit 1 when the
// file is missing, unreadable or damaged (the complete chunks before the damage are still
// listed), 2 for a bad flag.
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.h"
#include "derivlab/mcap/reader.h"

namespace derivlab::cli {
namespace {

struct InspectArgs {
  std::string file;
  bool json = false;
};

// "2023-11-14T22:13:20.000000000Z" for nanoseconds since the Unix epoch.
std::string UtcTime(std::uint64_t ns) {
  const auto s = static_cast<std::time_t>(ns / 1'000'000'000ULL);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[64];
  const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(buf + n, sizeof buf - n, ".%09lluZ",
                static_cast<unsigned long long>(ns % 1'000'000'000ULL));
  return buf;
}

std::uint64_t ChannelMessages(const mcap::Recording& r, std::uint16_t id) {
  const auto it = r.statistics.channel_message_counts.find(id);
  return it == r.statistics.channel_message_counts.end() ? 0 : it->second;
}

nlohmann::json ToJson(const mcap::Recording& r) {
  nlohmann::json j;
  j["file"] = r.file;
  j["file_size"] = r.file_size;
  j["library"] = r.header.library;
  j["profile"] = r.header.profile;
  j["start_ns"] = r.statistics.message_start_time_ns;
  j["end_ns"] = r.statistics.message_end_time_ns;
  j["messages"] = r.statistics.message_count;
  j["chunks"] = r.chunks_read;
  j["summary_intact"] = r.summary_intact;
  // What the file's own Statistics record says (null without an intact summary).
  j["summary"] = nullptr;
  if (r.summary_statistics) {
    j["summary"] = {{"messages", r.summary_statistics->message_count},
                    {"chunks", r.summary_statistics->chunk_count}};
  }
  j["channels"] = nlohmann::json::array();
  for (const auto& [id, c] : r.channels) {
    const mcap::Schema* s = r.SchemaOf(c);
    j["channels"].push_back({{"id", id},
                             {"topic", c.topic},
                             {"schema_name", s ? s->name : ""},
                             {"schema_encoding", s ? s->encoding : ""},
                             {"message_encoding", c.message_encoding},
                             {"messages", ChannelMessages(r, id)}});
  }
  j["metadata"] = nlohmann::json::array();
  for (const auto& m : r.metadata)
    j["metadata"].push_back({{"name", m.name}, {"metadata", m.metadata}});
  j["attachments"] = nlohmann::json::array();
  for (const auto& a : r.attachments) {
    j["attachments"].push_back({{"name", a.name},
                                {"media_type", a.media_type},
                                {"size", a.data.size()},
                                {"log_time_ns", a.log_time_ns}});
  }
  j["problems"] = nlohmann::json::array();
  for (const auto& p : r.problems) j["problems"].push_back(r.Describe(p));
  return j;
}

void PrintText(const mcap::Recording& r) {
  const mcap::Statistics& s = r.statistics;
  std::printf("file:        %s (%llu bytes)\n", r.file.c_str(),
              static_cast<unsigned long long>(r.file_size));
  std::printf("library:     %s\n", r.header.library.c_str());
  std::printf("profile:     %s\n", r.header.profile.empty() ? "(none)" : r.header.profile.c_str());
  if (s.message_count > 0) {
    std::printf("start:       %s (%llu ns)\n", UtcTime(s.message_start_time_ns).c_str(),
                static_cast<unsigned long long>(s.message_start_time_ns));
    std::printf("end:         %s (%llu ns)\n", UtcTime(s.message_end_time_ns).c_str(),
                static_cast<unsigned long long>(s.message_end_time_ns));
    std::printf("duration:    %.3f s\n",
                static_cast<double>(s.message_end_time_ns - s.message_start_time_ns) * 1e-9);
  }
  std::string summary = " (no intact summary)";
  if (r.summary_statistics) {
    const mcap::Statistics& f = *r.summary_statistics;
    summary = f.message_count == s.message_count && f.chunk_count == r.chunks_read
                  ? ""
                  : " (the summary lists " + std::to_string(f.message_count) + " in " +
                        std::to_string(f.chunk_count) + ")";
  }
  std::printf("messages:    %llu in %u chunks%s\n",
              static_cast<unsigned long long>(s.message_count), r.chunks_read, summary.c_str());
  std::printf("channels:    %zu\n", r.channels.size());
  if (!r.channels.empty()) {
    std::printf("  %5s  %-32s %-28s %-10s %-10s %10s\n", "id", "topic", "schema", "schema enc",
                "msg enc", "messages");
  }
  for (const auto& [id, c] : r.channels) {
    const mcap::Schema* sc = r.SchemaOf(c);
    std::printf("  %5u  %-32s %-28s %-10s %-10s %10llu\n", id, c.topic.c_str(),
                sc ? sc->name.c_str() : "(none)", sc ? sc->encoding.c_str() : "",
                c.message_encoding.c_str(),
                static_cast<unsigned long long>(ChannelMessages(r, id)));
  }
  std::printf("metadata:    %zu\n", r.metadata.size());
  for (const auto& m : r.metadata) {
    std::string keys;
    for (const auto& [k, v] : m.metadata) keys += (keys.empty() ? "" : ", ") + k;
    std::printf("  %s: %s\n", m.name.c_str(), keys.empty() ? "(no keys)" : keys.c_str());
  }
  std::printf("attachments: %zu\n", r.attachments.size());
  for (const auto& a : r.attachments) {
    std::printf("  %s (%s, %zu bytes)\n", a.name.c_str(), a.media_type.c_str(), a.data.size());
  }
  std::printf("problems:    %s\n",
              r.problems.empty() ? "none" : std::to_string(r.problems.size()).c_str());
  for (const auto& p : r.problems) std::printf("  %s\n", r.Describe(p).c_str());
}

void RunInspect(const InspectArgs& a) {
  mcap::ReadOptions options;
  options.keep_messages = false;  // a listing counts them: a large file needs no copy of them
  const mcap::Recording r = mcap::ReadFile(a.file, options);  // ReadError: main prints it
  if (a.json) {
    // A name that is not UTF-8 (a damaged or foreign file) is printed with U+FFFD in place of
    // its bad bytes rather than failing the whole listing.
    std::cout << ToJson(r).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    PrintText(r);
  }
  if (!r.ok()) {
    std::fflush(stdout);
    for (const auto& p : r.problems) std::fprintf(stderr, "error: %s\n", r.Describe(p).c_str());
    SetExitCode(1);
  }
}

const bool kRegistered = RegisterCommand("inspect", [](CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* sub = app.add_subcommand(
      "inspect",
      "Describe an MCAP recording: writer, time span, channels (topic, schema, encodings, "
      "messages), metadata, attachments and any damage found (byte offset and what was "
      "expected). Exit 1 for a missing or damaged file.");
  sub->add_option("file", args->file, "the .mcap file")->required();
  sub->add_flag("--json", args->json, "print one JSON object instead of text");
  sub->callback([args] { RunInspect(*args); });
});

}  // namespace
}  // namespace derivlab::cli
