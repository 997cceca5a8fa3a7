// Writes the binary seed corpora of the fuzz harnesses into OUT/<harness>/ (run by hand, the
// outputs are committed):   fuzz_make_seeds OUT
//   fuzz_mcap: small recordings of derivlab/measurement samples as the recorder writes them
//     (zstd and uncompressed chunks, a metadata record and an attachment, two sources);
//   fuzz_msg_validate: one valid sample of each message type, behind its type byte.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "derivlab/mcap/cdr.h"
#include "derivlab/mcap/measurements.h"
#include "derivlab/mcap/writer.h"
#include "derivlab/msg/topics.h"

namespace fs = std::filesystem;
using namespace derivlab;

namespace {

std::vector<std::uint8_t> EncodeMeasurement(const std::string& source, std::uint64_t seq, double t_s,
                                            double ts_s,
                                            const std::vector<std::pair<std::string, double>>& ch) {
  mcap::cdr::Writer w;
  w.WriteString(source);
  w.Write(seq);
  w.Write(t_s);
  w.Write(ts_s);
  w.Write(static_cast<std::int64_t>(1'700'000'000'000'000'000LL + static_cast<std::int64_t>(seq)));
  w.Write(static_cast<std::uint8_t>(ch.size()));
  for (int i = 0; i < mcap::kMaxMeasurementChannels; ++i) {
    const bool used = i < static_cast<int>(ch.size());
    w.WriteString(used ? ch[i].first : "");
    w.Write(used ? ch[i].second : 0.0);
  }
  return w.bytes();
}

void Recording(const fs::path& file, mcap::Compression compression, int samples) {
  mcap::WriterOptions o;
  o.compression = compression;
  o.chunk_size_bytes = 1024;
  mcap::Writer w(file, o);
  const auto schema = w.AddSchema("derivlab::msg::Measurement", "omgidl",
                                  "module derivlab { module msg { struct Measurement; }; };\n");
  const auto meas = w.AddChannel(schema, mcap::kMeasurementTopic, "cdr");
  w.WriteMetadata({"run", {{"run_id", "seed"}}});
  const double ts = 0.01;
  for (int k = 0; k < samples; ++k) {
    const std::uint64_t log = 1'800'000'000'000'000'000ULL + static_cast<std::uint64_t>(k) * 10'000'000ULL;
    const auto a = EncodeMeasurement("chen", k, k * ts, ts,
                                     {{"x1", std::sin(k * ts)}, {"x2", k == 3 ? NAN : std::cos(k * ts)}});
    w.WriteMessage(meas, 2 * k, log, log, a.data(), a.size());
    const auto b = EncodeMeasurement("pend", k, k * ts, ts, {{"phi", 0.1 * k}});
    w.WriteMessage(meas, 2 * k + 1, log + 1, log, b.data(), b.size());
  }
  mcap::Attachment att;
  att.name = "note.txt";
  att.media_type = "text/plain";
  att.data = {'s', 'e', 'e', 'd'};
  w.WriteAttachment(att);
  w.Close();
}

template <class T>
void Sample(const fs::path& file, std::uint8_t type, const T& t) {
  std::ofstream out(file, std::ios::binary);
  out.put(static_cast<char>(type));
  out.write(reinterpret_cast<const char*>(&t), sizeof t);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const fs::path out = argv[1];
  fs::create_directories(out / "fuzz_mcap");
  Recording(out / "fuzz_mcap" / "zstd.mcap", mcap::Compression::kZstd, 12);
  Recording(out / "fuzz_mcap" / "uncompressed.mcap", mcap::Compression::kNone, 12);

  const fs::path v = out / "fuzz_msg_validate";
  fs::create_directories(v);
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "chen");
  m.seq = 3;
  m.ts_s = 0.001;
  m.t_s = 0.003;
  m.count = 2;
  msg::SetName(m.channels[0].name, "x1");
  m.channels[0].value = 0.5;
  msg::SetName(m.channels[1].name, "x2");
  m.channels[1].value = -0.5;
  Sample(v / "measurement", 0, m);
  derivlab_msg_GroundTruth g{};
  msg::SetName(g.source, "chen");
  g.t_s = 0.003;
  g.count = 1;
  msg::SetName(g.channels[0].name, "x1");
  g.channels[0].count = 2;
  g.channels[0].d[0] = 0.5;
  g.channels[0].d[1] = 1.5;
  Sample(v / "ground_truth", 2, g);
  derivlab_msg_Estimate e{};
  msg::SetName(e.variant_id, "m1");
  msg::SetName(e.channel, "x1");
  msg::SetName(e.source, "est-m1");
  e.deriv = 1;
  e.order = 2;
  e.status = derivlab_msg_ESTIMATE_READY;
  e.sample_t_s = 1.0;
  e.eval_t_s = 0.975;
  e.window_s = 0.05;
  e.d[0] = 1;
  e.d[1] = 2;
  e.d[2] = 3;
  e.value = 2;
  Sample(v / "estimate", 3, e);
  derivlab_msg_EstimatorControl c{};
  msg::SetName(c.variant_id, "m1");
  msg::SetName(c.estimator, "est-m1");
  msg::SetName(c.channel, "x1");
  c.action = derivlab_msg_CONTROL_ADD;
  c.deriv = 1;
  c.order = 2;
  c.window_s = 0.05;
  msg::SetName(c.at, "center");
  msg::SetName(c.family, "ls");
  Sample(v / "estimator_control", 4, c);
  derivlab_msg_ControlCommand u{};
  msg::SetName(u.source, "controller");
  msg::SetName(u.plant, "pendulum");
  u.mode = derivlab_msg_MODE_IDLE;
  u.t_s = 0.5;
  u.u = 0.25;
  Sample(v / "control_command", 5, u);
  derivlab_msg_FaultReport f{};
  msg::SetName(f.source, "diagnosis");
  f.kind = derivlab_msg_FAULT_NONE;
  f.decision_t_s = 2.0;
  Sample(v / "fault_report", 7, f);
  derivlab_msg_ServiceHealth h{};
  msg::SetName(h.service, "est-m1");
  msg::SetName(h.kind, "estimator");
  h.state = derivlab_msg_SERVICE_STARTING;
  h.uptime_s = 1.5;
  Sample(v / "service_health", 8, h);
  return 0;
}
