// Bad input reaches a running estimator (NaN, duplicate, out-of-order sequence numbers, a
// missing channel) and bad configs reach every service: each gives a counted rejection or a
// clear error naming file, field and value; nothing crashes.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <limits>

#include "lab_harness.h"

namespace derivlab::labtest {
namespace {

derivlab_msg_Measurement Sample(std::uint64_t seq, double value, bool with_x1 = true) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "chen");
  m.seq = seq;
  m.ts_s = 0.001;
  m.t_s = static_cast<double>(seq) * 0.001;
  m.pub_time_ns = dds::WallTimeNs();
  m.count = 1;
  msg::SetName(m.channels[0].name, with_x1 ? "x1" : "x2");
  m.channels[0].value = value;
  return m;
}

TEST(LabBadInput, NanDuplicateOutOfOrderAndMissingChannelAreRejectedAndCounted) {
  UseDomain(19);
  const auto dir = ScratchDir("badinput");
  Collector col;
  Process est({Bin("derivlab-estimator"), "--config",
               WriteFile(dir, "est.textproto",
                         "name: \"est-bad\"\nts_s: 0.001\nsigma: 0.01\nlossless: true\n"
                         "health_period_s: 0.2\n"
                         "variant { id: \"vb\" channel: \"x1\" deriv: 1 order: 1 window_s: 0.05 }\n")},
              dir / "est.log");
  dds::Writer<derivlab_msg_Measurement> w(col.participant(),
                                          dds::SensorStreamQos(0.001, dds::Delivery::kLossless));
  ASSERT_TRUE(w.WaitForReaders(1, 20)) << est.Log();
  ASSERT_TRUE(col.WaitForEstimators(1, 20)) << est.Log();
  auto x = [](std::uint64_t k) { return std::sin(static_cast<double>(k) * 0.001); };
  std::vector<derivlab_msg_Measurement> in;
  for (std::uint64_t k = 0; k < 100; ++k) in.push_back(Sample(k, x(k)));
  in.push_back(Sample(100, std::numeric_limits<double>::quiet_NaN()));  // NaN
  in.push_back(Sample(101, x(101)));
  in.push_back(Sample(101, x(101)));  // duplicate
  in.push_back(Sample(50, x(50)));    // out of order
  for (std::uint64_t k = 102; k <= 150; ++k) in.push_back(Sample(k, x(k)));
  in.push_back(Sample(151, x(151), false));  // no x1 channel
  for (std::uint64_t k = 152; k <= 200; ++k) in.push_back(Sample(k, x(k)));
  for (const auto& m : in) ASSERT_TRUE(w.Write(m));

  ASSERT_TRUE(col.WaitFor([&] { return col.Count("vb") >= in.size(); }, 30))
      << col.Count("vb") << " of " << in.size() << "\n" << est.Log();
  const auto e = col.Estimates("vb");
  ASSERT_EQ(e.size(), in.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    ASSERT_EQ(e[i].seq, i + 1);
    ASSERT_EQ(e[i].source_seq, in[i].seq);
  }
  EXPECT_EQ(e[100].status, derivlab_msg_ESTIMATE_REJECTED);
  EXPECT_EQ(e[100].reject, derivlab_msg_REJECT_NON_FINITE);
  EXPECT_TRUE(std::isnan(e[100].value));
  // The NaN sample is a hole in the window: the next estimates are exact fits on the samples
  // present (degraded), not a failure.
  EXPECT_EQ(e[101].status, derivlab_msg_ESTIMATE_DEGRADED);
  EXPECT_EQ(e[102].reject, derivlab_msg_REJECT_DUPLICATE);
  EXPECT_EQ(e[103].reject, derivlab_msg_REJECT_OUT_OF_ORDER);
  EXPECT_EQ(e[153].reject, derivlab_msg_REJECT_NO_CHANNEL);
  int rejected = 0;
  for (const auto& s : e) {
    if (s.status == derivlab_msg_ESTIMATE_REJECTED) {
      ++rejected;
      continue;
    }
    if (s.status == derivlab_msg_ESTIMATE_NOT_READY) continue;
    // x1 = sin t: the M = 1 estimate is x1' (= cos) about T/2 = 25 ms earlier.
    EXPECT_NEAR(s.value, std::cos(s.sample_t_s - 0.025), 2e-3) << "seq " << s.seq;
  }
  EXPECT_EQ(rejected, 4);
  // The samples around the missing one were accepted; the last ones still estimate.
  EXPECT_NE(e.back().status, derivlab_msg_ESTIMATE_NOT_READY);

  ASSERT_TRUE(col.WaitFor([&] {
    auto h = col.Health("est-bad");
    return h && h->samples_in == in.size() && h->rejected_other == 1;
  }, 10));
  const auto h = *col.Health("est-bad");
  EXPECT_EQ(h.rejected_non_finite, 1u);
  EXPECT_EQ(h.rejected_duplicate, 1u);
  EXPECT_EQ(h.rejected_out_of_order, 1u);
  EXPECT_EQ(h.rejected_other, 1u);
  EXPECT_EQ(h.gaps, 0u);
  EXPECT_EQ(h.samples_out, in.size());
  ASSERT_TRUE(est.running()) << est.Log();
  est.Signal(SIGTERM);
  ASSERT_TRUE(est.Wait(20));
  EXPECT_EQ(est.exit_code(), 0) << est.Log();
}

struct BadConfig {
  const char* service;
  const char* text;
  const char* expect;  // in the error message, after the file name
};

TEST(LabBadConfig, EveryServiceRejectsABadConfigNamingFileFieldAndValue) {
  const auto dir = ScratchDir("badconfig");
  const BadConfig cases[] = {
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 2 order: 1 window_s: 0.05 }\n",
       ": field \"variant[0].order\": value 1 is below deriv 2"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 order: 1 window_s: 0.0505 }\n",
       ": field \"variant[0]\": value \"v\" is invalid"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" order: 1 window_s: 0.05 at: \"middle\" }\n",
       ": field \"variant[0].at\": value \"middle\""},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 family: \"kalman\" q: -1 }\n",
       ": field \"variant[0].q\": value -1 is not positive"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 family: \"butterworth\" cutoff_hz: 600 }\n",
       ": field \"variant[0].cutoff_hz\": value 600 is not below the Nyquist frequency 500 Hz"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 family: \"jacobi\" order: 1 window_s: 0.05 alpha: -2 }\n",
       ": field \"variant[0].alpha\": value -2 is not above -1"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 family: \"spline\" }\n",
       ": field \"variant[0].family\": value \"spline\" is not ls, jacobi, kalman, levant or butterworth"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\" deriv: 1 family: \"levant\" window_s: 0.05 }\n",
       ": field \"variant[0].window_s\": value 0.05 is not a parameter of family levant"},
      {"derivlab-estimator", "ts_s: 0.001\nvariant { id: \"v\" channel: \"x1\"\n",
       ":3:1: "},  // unterminated message: reported at the end of the file
      {"derivlab-plant", "ts_s: -0.001\nchen {}\n", ": field \"ts_s\": value -0.001 is not a positive"},
      {"derivlab-plant", "ts_s: 0.001\nnoise { sigma: -1 }\nchen {}\n", ": field \"noise.sigma\": value -1"},
      {"derivlab-plant", "ts_s: 0.001\nchen { x0: [1, 2] }\n", ": field \"chen.x0\": value 2 values given"},
      {"derivlab-plant", "ts_s: 0.001\npacing: SOMETIMES\nchen {}\n",
       ":3:1: Unknown enumeration value of \"SOMETIMES\" for field \"pacing\""},
      {"derivlab-plant", "ts_s: 0.001\n", ": field \"model\": is required"},
  };
  int i = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const auto file = WriteFile(dir, "bad" + std::to_string(i) + ".textproto", c.text);
    auto [code, out] = RunToEnd({Bin(c.service), "--config", file.string()}, 20,
                                dir / ("bad" + std::to_string(i++) + ".log"));
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("error: " + file.string() + c.expect), std::string::npos) << out;
    EXPECT_EQ(out.find("started"), std::string::npos) << "it started anyway:\n" << out;
  }
  auto [code, out] = RunToEnd({Bin("derivlab-estimator"), "--config", (dir / "missing.textproto").string()},
                              20, dir / "missing.log");
  EXPECT_EQ(code, 2);
  EXPECT_NE(out.find("missing.textproto: cannot read"), std::string::npos) << out;
  std::tie(code, out) = RunToEnd({Bin("derivlab-plant")}, 20, dir / "noflag.log");
  EXPECT_NE(code, 0);
  EXPECT_NE(out.find("--config"), std::string::npos) << out;
}

TEST(LabBadConfig, BadDomainIsAClearError) {
  const auto dir = ScratchDir("baddomain");
  setenv("DERIVLAB_DOMAIN", "lab", 1);
  auto [code, out] = RunToEnd({Bin("derivlab-plant"), "--config",
                               WriteFile(dir, "p.textproto", "ts_s: 0.001\nchen {}\n").string()},
                              20, dir / "p.log");
  unsetenv("DERIVLAB_DOMAIN");
  EXPECT_NE(code, 0);
  EXPECT_NE(out.find("DERIVLAB_DOMAIN: value \"lab\""), std::string::npos) << out;
}

}  // namespace
}  // namespace derivlab::labtest
