// Bad DDS samples of every reason msg::Validate knows (non-finite, bad time, out of range,
// unknown id) reach the running services: each service keeps running, counts the reason in
// its health and uses none of them. (Enum values out of range are left out: Cyclone refuses
// to write them, so they cannot be sent; tests/msg/validate_test.cpp covers them.)
// Also: add-variant on a channel the plant does not publish is refused and changes nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "lab_harness.h"

namespace derivlab::labtest {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTs = 0.001;

derivlab_msg_Measurement Sample(const std::string& source, std::uint64_t seq,
                                const std::vector<std::pair<std::string, double>>& channels) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, source);
  m.seq = seq;
  m.ts_s = kTs;
  m.t_s = static_cast<double>(seq) * kTs;
  m.pub_time_ns = dds::WallTimeNs();
  m.count = static_cast<std::uint8_t>(channels.size());
  for (std::size_t i = 0; i < channels.size(); ++i) {
    msg::SetName(m.channels[i].name, channels[i].first);
    m.channels[i].value = channels[i].second;
  }
  return m;
}

// The measurements every service test sends: one of each reason (5 in all: bad time x2,
// out of range, unknown id, non-finite time), each for `seq` or an absurd one.
std::vector<derivlab_msg_Measurement> BadMeasurements(const std::string& source, std::uint64_t seq,
                                                      const std::vector<std::pair<std::string, double>>& ch) {
  std::vector<derivlab_msg_Measurement> out;
  auto m = Sample(source, seq, ch);
  m.t_s = 5.0;  // not seq * ts_s
  out.push_back(m);
  m = Sample(source, 1'000'000'000'000'000ULL, ch);  // t_s = 1e12 s: huge
  out.push_back(m);
  m = Sample(source, seq, ch);
  m.count = derivlab_msg_MAX_CHANNELS + 1;
  out.push_back(m);
  m = Sample(source, seq, ch);
  m.channels[0].name[0] = '\0';
  out.push_back(m);
  m = Sample(source, seq, ch);
  m.t_s = kNaN;
  out.push_back(m);
  return out;
}

// Waits for `service`'s health to satisfy `pred`; returns the newest sample.
template <class P>
derivlab_msg_ServiceHealth WaitHealth(const Collector& col, const std::string& service, P&& pred) {
  col.WaitFor([&] {
    const auto h = col.Health(service);
    return h && pred(*h);
  }, 15);
  const auto h = col.Health(service);
  return h ? *h : derivlab_msg_ServiceHealth{};
}

TEST(BadSamples, EstimatorCountsBadMeasurementsAndControlsAndUsesNone) {
  UseDomain(21);
  const auto dir = ScratchDir("badsamples-estimator");
  Collector col;
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "est.textproto",
                         "name: \"est-v\"\nts_s: 0.001\nsigma: 0.01\nlossless: true\nhealth_period_s: 0.2\n"
                         "variant { id: \"vb\" channel: \"x1\" deriv: 1 order: 1 window_s: 0.01 }\n")},
              dir / "est.log");
  dds::Writer<derivlab_msg_Measurement> w(col.participant(), dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  ASSERT_TRUE(w.WaitForReaders(1, 20)) << est.Log();
  ASSERT_TRUE(col.WaitForEstimators(1, 20)) << est.Log();
  const std::vector<std::pair<std::string, double>> ch{{"x1", 0.0}, {"x2", 0.0}};
  auto good = [&](std::uint64_t k) {
    return Sample("chen", k, {{"x1", 2.0 * static_cast<double>(k) * kTs}, {"x2", 0.0}});
  };
  for (std::uint64_t k = 0; k < 20; ++k) ASSERT_TRUE(w.Write(good(k)));
  for (const auto& m : BadMeasurements("chen", 20, ch)) ASSERT_TRUE(w.Write(m));
  auto no_source = good(20);
  no_source.source[0] = '\0';
  ASSERT_TRUE(w.Write(no_source));
  for (std::uint64_t k = 20; k < 40; ++k) ASSERT_TRUE(w.Write(good(k)));

  // Exactly one estimate per good measurement, in sequence: the huge seq was not taken as the
  // newest (that would have refused all later ones as out of order).
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("vb") >= 40; }, 20)) << col.Count("vb") << "\n" << est.Log();
  const auto h = WaitHealth(col, "est-v", [](const auto& h) { return h.samples_out >= 40 && h.rejected_bad_time == 2; });
  const auto e = col.Estimates("vb");
  ASSERT_EQ(e.size(), 40u);
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_EQ(e[i].source_seq, i);
    EXPECT_NE(e[i].status, derivlab_msg_ESTIMATE_REJECTED) << i;
    if (e[i].status == derivlab_msg_ESTIMATE_READY) {
      EXPECT_NEAR(e[i].value, 2.0, 1e-9) << i;  // x1 = 2t
    }
  }
  EXPECT_EQ(h.rejected_bad_time, 2u);
  EXPECT_EQ(h.rejected_out_of_range, 1u);
  EXPECT_EQ(h.rejected_unknown_id, 2u);
  EXPECT_EQ(h.rejected_non_finite, 1u);
  EXPECT_EQ(h.rejected_out_of_order, 0u);
  EXPECT_EQ(h.rejected_duplicate, 0u);
  EXPECT_EQ(h.samples_out, 40u);

  // Control requests broken in one field each: counted, no variant added or changed.
  dds::Writer<derivlab_msg_EstimatorControl> cw(col.participant(), dds::ControlQos());
  ASSERT_TRUE(cw.WaitForReaders(1, 20));
  auto add = [](const std::string& id) {
    derivlab_msg_EstimatorControl c{};
    msg::SetName(c.variant_id, id);
    c.action = derivlab_msg_CONTROL_ADD;
    msg::SetName(c.estimator, "est-v");
    msg::SetName(c.channel, "x1");
    c.deriv = 1;
    c.order = 1;
    c.window_s = 0.01;
    return c;
  };
  auto c = add("n1");
  c.window_s = kNaN;
  ASSERT_TRUE(cw.Write(c));
  c = add("n2");
  c.window_s = 1e6;
  ASSERT_TRUE(cw.Write(c));
  c = add("n3");
  c.order = 9;
  ASSERT_TRUE(cw.Write(c));
  c = add("");
  ASSERT_TRUE(cw.Write(c));
  c = add("n4");
  c.channel[0] = '\0';
  ASSERT_TRUE(cw.Write(c));
  c = add("vb");  // a CHANGE of vb to order 9: refused as out of range, vb stays M = 1
  c.action = derivlab_msg_CONTROL_CHANGE;
  c.order = 9;
  ASSERT_TRUE(cw.Write(c));
  ASSERT_TRUE(cw.WaitForAcks(10));
  const auto h2 = WaitHealth(col, "est-v", [](const auto& h) { return h.rejected_out_of_range >= 3; });
  EXPECT_EQ(h2.rejected_non_finite, 2u);    // + window NaN
  EXPECT_EQ(h2.rejected_bad_time, 3u);      // + window 1e6 s
  EXPECT_EQ(h2.rejected_out_of_range, 3u);  // + order 9 twice
  EXPECT_EQ(h2.rejected_unknown_id, 4u);    // + empty id, empty channel
  EXPECT_EQ(h2.variants, 1u);
  for (std::uint64_t k = 40; k < 45; ++k) ASSERT_TRUE(w.Write(good(k)));
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("vb") >= 45; }, 20)) << est.Log();
  EXPECT_EQ(col.Estimates("vb").back().order, 1);
  for (const char* id : {"n1", "n2", "n3", "n4"}) EXPECT_EQ(col.Count(id), 0u) << id;
  ASSERT_TRUE(est.running()) << est.Log();
  est.Signal(SIGTERM);
  ASSERT_TRUE(est.Wait(20));
  EXPECT_EQ(est.exit_code(), 0) << est.Log();
}

derivlab_msg_Estimate GoodEstimate(const std::string& id, std::uint64_t seq) {
  derivlab_msg_Estimate e{};
  msg::SetName(e.variant_id, id);
  msg::SetName(e.channel, "x1");
  msg::SetName(e.estimator, "est-t");
  msg::SetName(e.source, "chen");
  e.seq = seq;
  e.source_seq = seq;
  e.sample_t_s = static_cast<double>(seq) * kTs;
  e.eval_t_s = e.sample_t_s;
  e.deriv = 1;
  e.order = 1;
  e.window_s = 0.01;
  e.eval_offset_s = 0.01;
  e.d[0] = 0;
  e.d[1] = 1;
  e.value = 1;
  e.status = derivlab_msg_ESTIMATE_READY;
  e.pub_time_ns = dds::WallTimeNs();
  return e;
}

// Estimates of each reason (8: unknown id x3, out of range x2, bad time x2, non-finite);
// `id` names the ones with a variant id.
std::vector<derivlab_msg_Estimate> BadEstimates(const std::string& id) {
  std::vector<derivlab_msg_Estimate> out;
  auto e = GoodEstimate("", 1);
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.channel[0] = '\0';
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.source[0] = '\0';
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.order = 7;
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.deriv = 2;  // above order 1
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.window_s = 0;
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.sample_t_s = -3;
  out.push_back(e);
  e = GoodEstimate(id, 1);
  e.value = kNaN;
  out.push_back(e);
  return out;
}

TEST(BadSamples, MonitorCountsBadEstimatesTruthHealthAndControlsAndReportsNoGhost) {
  UseDomain(22);
  const auto dir = ScratchDir("badsamples-monitor");
  setenv("DERIVLAB_OUT", dir.c_str(), 1);
  std::filesystem::remove(dir / "report.json");
  Collector col;
  Process mon({Bin("derivlab-monitor"), "--config",
               WriteFile(dir, "mon.textproto",
                         "name: \"monitor\"\nts_s: 0.001\nsource: \"chen\"\nplots: false\n"
                         "health_period_s: 0.2\nstartup_timeout_s: 60\n")},
              dir / "mon.log");
  unsetenv("DERIVLAB_OUT");
  dds::Writer<derivlab_msg_Estimate> ew(col.participant(), dds::EstimateQos(kTs, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_GroundTruth> tw(col.participant(), dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_ServiceHealth> hw(col.participant(), dds::HealthQos(0.1));  // offers what the monitor asks
  dds::Writer<derivlab_msg_EstimatorControl> cw(col.participant(), dds::ControlQos());
  ASSERT_TRUE(ew.WaitForReaders(2, 20)) << mon.Log();  // the monitor's and the collector's
  ASSERT_TRUE(tw.WaitForReaders(2, 20));
  ASSERT_TRUE(hw.WaitForReaders(2, 20));
  ASSERT_TRUE(cw.WaitForReaders(1, 20));

  for (const auto& e : BadEstimates("ghost")) ASSERT_TRUE(ew.Write(e));
  derivlab_msg_GroundTruth g{};
  msg::SetName(g.source, "chen");
  g.seq = 1;
  g.t_s = kTs;
  g.count = 1;
  msg::SetName(g.channels[0].name, "x1");
  g.channels[0].count = 2;
  auto t = g;
  t.count = derivlab_msg_MAX_CHANNELS + 1;
  ASSERT_TRUE(tw.Write(t));
  t = g;
  t.channels[0].d[1] = kNaN;
  ASSERT_TRUE(tw.Write(t));
  t = g;
  t.t_s = -1;
  ASSERT_TRUE(tw.Write(t));
  t = g;
  t.source[0] = '\0';
  ASSERT_TRUE(tw.Write(t));
  derivlab_msg_ServiceHealth h{};
  msg::SetName(h.service, "impostor");
  msg::SetName(h.kind, "estimator");
  h.uptime_s = kNaN;
  ASSERT_TRUE(hw.Write(h));
  msg::SetName(h.service, "nameless");
  h.uptime_s = 1;
  h.kind[0] = '\0';
  ASSERT_TRUE(hw.Write(h));
  derivlab_msg_EstimatorControl c{};
  msg::SetName(c.variant_id, "ghost");
  c.action = derivlab_msg_CONTROL_REMOVE;
  c.deriv = 9;
  ASSERT_TRUE(cw.Write(c));

  const auto mh = WaitHealth(col, "monitor", [](const auto& h) {
    return h.rejected_unknown_id >= 5 && h.rejected_out_of_range >= 4 && h.rejected_bad_time >= 3 &&
           h.rejected_non_finite >= 3;
  });
  EXPECT_EQ(mh.rejected_unknown_id, 5u);    // 3 estimates, 1 truth, 1 health
  EXPECT_EQ(mh.rejected_out_of_range, 4u);  // 2 estimates, 1 truth, 1 control
  EXPECT_EQ(mh.rejected_bad_time, 3u);      // 2 estimates, 1 truth
  EXPECT_EQ(mh.rejected_non_finite, 3u);    // 1 estimate, 1 truth, 1 health
  EXPECT_EQ(mh.variants, 0u);
  ASSERT_TRUE(mon.running()) << mon.Log();
  mon.Signal(SIGTERM);
  ASSERT_TRUE(mon.Wait(30));
  EXPECT_EQ(mon.exit_code(), 0) << mon.Log();
  std::ifstream f(dir / "report.json");
  ASSERT_TRUE(f) << mon.Log();
  const auto report = nlohmann::json::parse(f);
  EXPECT_TRUE(report["variants"].empty()) << report["variants"].dump(1);
  for (const auto& s : report["services"]) {
    EXPECT_NE(s["service"], "impostor");
    EXPECT_NE(s["service"], "nameless");
    if (s["service"] == "monitor") {
      EXPECT_TRUE(s.contains("rejected_unknown_id")) << s.dump();
    }
  }
}

}  // namespace
}  // namespace derivlab::labtest

namespace derivlab::labtest {
namespace {

std::pair<int, std::string> AddVariant(const std::filesystem::path& dir, const std::string& id,
                                       const std::string& channel, const std::string& log) {
  return RunToEnd({Bin("derivlab"), "lab", "add-variant", "--id", id, "--estimator", "est-m1", "--channel",
                   channel, "--deriv", "1", "--order", "1", "--window", "0.05", "--timeout", "10"},
                  40, dir / log);
}

TEST(RefusedVariant, AnUnknownChannelIsRefusedNamingTheKnownOnesAndNothingChanges) {
  UseDomain(23);
  const auto dir = ScratchDir("refused-variant");
  setenv("DERIVLAB_OUT", dir.c_str(), 1);
  std::filesystem::remove(dir / "report.json");
  Collector col;
  const std::string config_dir = std::string(DERIVLAB_SOURCE_DIR) + "/deploy/config/";
  Process est({Bin("derivlab-estimator"), "--config", config_dir + "estimator-chen-m1.textproto"}, dir / "est.log");
  Process mon({Bin("derivlab-monitor"), "--config",
               WriteFile(dir, "mon.textproto",
                         "name: \"monitor\"\nts_s: 0.001\nsource: \"chen\"\nplots: false\nhealth_period_s: 0.5\n")},
              dir / "mon.log");
  unsetenv("DERIVLAB_OUT");
  ASSERT_TRUE(col.WaitForEstimators(1, 20)) << est.Log();

  // No measurement yet and no channel list in its config: the channel cannot be checked.
  auto [code, out] = AddVariant(dir, "early", "x1", "early.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("estimator est-m1 refused variant early: channel \"x1\" cannot be checked"), std::string::npos)
      << out;

  Process plant({Bin("derivlab-plant"), "--config", config_dir + "plant-chen.textproto", "--duration", "30"},
                dir / "plant.log");
  ASSERT_TRUE(col.WaitFor([&] { return col.Count("m1") > 100; }, 30)) << est.Log() << plant.Log();

  std::tie(code, out) = AddVariant(dir, "bad", "nope", "bad.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("error: estimator est-m1 refused variant bad: channel \"nope\" is not measured by the plant "
                     "chen (known channels: x1, x2, x3)"),
            std::string::npos)
      << out;
  // The same request on a channel the plant publishes is accepted and confirmed.
  std::tie(code, out) = AddVariant(dir, "good", "x2", "good.log");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("variant good on est-m1: j=1 M=1 T=0.05 s"), std::string::npos) << out;

  // Removing an id the named estimator does not host is refused naming what it hosts; the same
  // change to it too.
  std::tie(code, out) = RunToEnd({Bin("derivlab"), "lab", "remove-variant", "--id", "nope", "--estimator", "est-m1",
                                  "--timeout", "10"},
                                 40, dir / "remove.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("error: estimator est-m1 refused variant nope: estimator est-m1 hosts no variant \"nope\" "
                     "(hosted: good, m1)"),
            std::string::npos)
      << out;
  std::tie(code, out) = RunToEnd({Bin("derivlab"), "lab", "set-variant", "--id", "nope", "--estimator", "est-m1",
                                  "--order", "2", "--timeout", "10"},
                                 40, dir / "change.log");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("error: estimator est-m1 refused variant nope: "), std::string::npos) << out;

  const auto h = WaitHealth(col, "est-m1", [](const auto& h) {
    return h.variants == 2 && h.rejected_unknown_id == 2 && h.rejected_other == 2;
  });
  EXPECT_EQ(h.variants, 2u);  // m1 and good
  EXPECT_EQ(h.rejected_unknown_id, 2u);  // early and bad
  EXPECT_EQ(h.rejected_other, 2u);       // the removal and the change of nope
  EXPECT_EQ(col.Count("bad"), 0u);
  EXPECT_EQ(col.Count("early"), 0u);

  mon.Signal(SIGTERM);
  ASSERT_TRUE(mon.Wait(30));
  EXPECT_EQ(mon.exit_code(), 0) << mon.Log();
  std::ifstream f(dir / "report.json");
  ASSERT_TRUE(f) << mon.Log();
  const auto report = nlohmann::json::parse(f);
  std::vector<std::string> ids;
  for (const auto& v : report["variants"]) ids.push_back(v["id"].get<std::string>());
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"good", "m1"})) << report["variants"].dump(1);
  for (const auto& v : report["variants"]) {
    EXPECT_EQ(v["deriv"], 1) << v.dump(1);  // no j = M = 0 entry
    EXPECT_EQ(v["order"], 1) << v.dump(1);
  }
  est.Signal(SIGTERM);
  plant.Signal(SIGTERM);
  EXPECT_TRUE(est.Wait(20));
  EXPECT_TRUE(plant.Wait(20));
}

}  // namespace
}  // namespace derivlab::labtest

namespace derivlab::labtest {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// The pendulum's measurement channels, and BadMeasurements plus one with a NaN value (6).
std::vector<derivlab_msg_Measurement> BadPendulumMeasurements() {
  const std::vector<std::pair<std::string, double>> ch{{"x", 0.6}, {"phi", 3.14}};
  auto out = BadMeasurements("plant", 0, ch);
  auto m = Sample("plant", 0, ch);
  m.channels[1].value = kNaN;
  out.push_back(m);
  return out;
}

// Writes every sample of `samples` on a new writer once `readers` readers matched it.
template <class T>
void Publish(dds::Participant& p, const dds::Qos& qos, const std::vector<T>& samples, std::uint32_t readers) {
  dds::Writer<T> w(p, qos);
  ASSERT_TRUE(w.WaitForReaders(readers, 20));
  for (const auto& s : samples) ASSERT_TRUE(w.Write(s));
  ASSERT_TRUE(w.WaitForAcks(10));
}

TEST(BadSamples, DiagnosisCountsBadMeasurementsAndEstimatesAndReportsNothing) {
  UseDomain(24);
  const auto dir = ScratchDir("badsamples-diagnosis");
  Collector col;
  dds::Reader<derivlab_msg_FaultReport> reports(col.participant(), dds::ControlQos());
  Process diag({Bin("derivlab-diagnosis"), "--config",
                std::string(DERIVLAB_SOURCE_DIR) + "/deploy/config/diagnosis-pendulum.textproto"},
               dir / "diag.log");
  // The plant's writer stays for the whole test: the diagnosis ends once its plant's measurement
  // writer is gone (EndReason::kPeerLost), and the counts below would then be cut short.
  dds::Writer<derivlab_msg_Measurement> mw(col.participant(), dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  ASSERT_TRUE(mw.WaitForReaders(1, 20)) << diag.Log();
  for (const auto& m : BadPendulumMeasurements()) ASSERT_TRUE(mw.Write(m));
  auto estimates = BadEstimates("diag-x");
  Publish(col.participant(), dds::EstimateQos(kTs, dds::Delivery::kLossless), estimates, 2);
  const auto h = WaitHealth(col, "diagnosis", [](const auto& h) {
    return h.rejected_bad_time + h.rejected_out_of_range + h.rejected_unknown_id + h.rejected_non_finite >= 14;
  });
  EXPECT_EQ(h.rejected_bad_time, 4u) << diag.Log();
  EXPECT_EQ(h.rejected_out_of_range, 3u);
  EXPECT_EQ(h.rejected_unknown_id, 4u);
  EXPECT_EQ(h.rejected_non_finite, 3u);
  EXPECT_EQ(h.samples_out, 0u);
  int got = 0;
  reports.Take([&](const derivlab_msg_FaultReport&, const dds::SampleInfo& info) { got += info.valid_data; });
  EXPECT_EQ(got, 0) << "a fault report from bad samples";
  ASSERT_TRUE(diag.running()) << diag.Log();
  diag.Signal(SIGTERM);
  ASSERT_TRUE(diag.Wait(20));
}

TEST(BadSamples, ControllerCountsBadMeasurementsEstimatesAndReportsAndCommandsNothing) {
  UseDomain(25);
  const auto dir = ScratchDir("badsamples-controller");
  Collector col;
  dds::Reader<derivlab_msg_ControlCommand> commands(col.participant(), dds::CommandQos(10.0));
  std::string cfg = ReadText(std::string(DERIVLAB_SOURCE_DIR) + "/deploy/config/controller-pendulum.textproto");
  const std::string wait = "wait_for_estimate_writers: 2";
  ASSERT_NE(cfg.find(wait), std::string::npos);
  cfg.replace(cfg.find(wait), wait.size(), "wait_for_estimate_writers: 1");  // this test's writer
  dds::Writer<derivlab_msg_Estimate> ew(col.participant(), dds::EstimateQos(kTs, dds::Delivery::kLossless));
  Process ctl({Bin("derivlab-controller"), "--config", WriteFile(dir, "ctl.textproto", cfg).string()},
              dir / "ctl.log");
  ASSERT_TRUE(ew.WaitForReaders(2, 20)) << ctl.Log();
  ASSERT_TRUE(commands.WaitForWriters(1, 20)) << ctl.Log();  // it runs its loop
  // The plant's writer stays for the whole test: a controller ends once its plant's measurement
  // writer is gone (EndReason::kPeerLost).
  dds::Writer<derivlab_msg_Measurement> mw(col.participant(), dds::SensorStreamQos(kTs, dds::Delivery::kLossless));
  ASSERT_TRUE(mw.WaitForReaders(1, 20)) << ctl.Log();
  for (const auto& m : BadPendulumMeasurements()) ASSERT_TRUE(mw.Write(m));
  for (const auto& e : BadEstimates("vel-x")) ASSERT_TRUE(ew.Write(e));
  derivlab_msg_FaultReport r{};
  msg::SetName(r.source, "diagnosis");
  r.seq = 1;
  r.kind = derivlab_msg_FAULT_ACTUATOR;
  r.estimate = kNaN;  // a fault without a size
  r.decision_t_s = 3;
  std::vector<derivlab_msg_FaultReport> bad{r};
  msg::SetName(r.source, "diagnosis-2");  // keep last 1 per source: one report per source
  r.estimate = 0.8;
  r.decision_t_s = 1e12;
  bad.push_back(r);
  r.decision_t_s = 3;
  r.source[0] = '\0';
  bad.push_back(r);
  Publish(col.participant(), dds::ControlQos(), bad, 1);
  const auto h = WaitHealth(col, "controller", [](const auto& h) {
    return h.rejected_bad_time + h.rejected_out_of_range + h.rejected_unknown_id + h.rejected_non_finite >= 17;
  });
  EXPECT_EQ(h.rejected_bad_time, 5u) << ctl.Log();
  EXPECT_EQ(h.rejected_out_of_range, 3u);
  EXPECT_EQ(h.rejected_unknown_id, 5u);
  EXPECT_EQ(h.rejected_non_finite, 4u);
  int got = 0;
  commands.Take([&](const derivlab_msg_ControlCommand&, const dds::SampleInfo& info) { got += info.valid_data; });
  EXPECT_EQ(got, 0) << "a command from bad samples\n" << ctl.Log();
  ASSERT_TRUE(ctl.running()) << ctl.Log();
  ctl.Signal(SIGTERM);
  ASSERT_TRUE(ctl.Wait(20));
}

}  // namespace
}  // namespace derivlab::labtest
