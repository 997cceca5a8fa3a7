// The Fig. 1/2 study: Theorem 1's delays measured on Chen's oscillator, the traces it returns,
// and the spec's refusals.
#include "derivlab/analysis/chen_study.h"

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace derivlab::analysis {
namespace {

TEST(ChenStudy, OrderJLagsHalfTheWindowAndOrderJPlus1DoesNot) {
  // Fig. 1: j = 1, T = 0.05 s, Ts = 1 ms.
  const ChenStudyResult r = RunChenStudy(ChenStudySpec{});
  ASSERT_EQ(r.orders.size(), 2u);
  EXPECT_EQ(r.n, 50);
  const ChenOrderResult& m1 = r.orders[0];
  const ChenOrderResult& m2 = r.orders[1];
  EXPECT_EQ(m1.order, 1);
  EXPECT_EQ(m2.order, 2);
  EXPECT_NEAR(m1.predicted_delay_s, 0.025, 1e-12);  // T/2
  EXPECT_NEAR(m1.measured.delay_s, 0.025, 0.001);
  EXPECT_NEAR(m2.predicted_delay_s, 0.0, 1e-12);
  EXPECT_LT(std::abs(m2.measured.delay_s), 0.003);
  EXPECT_FALSE(m1.measured.at_edge);
  // M = 1's error is mostly its delay: aligning removes most of it.
  EXPECT_LT(m1.measured.rms_error_aligned, 0.2 * m1.measured.rms_error);
  EXPECT_LT(m2.measured.rms_error, m1.measured.rms_error);
}

TEST(ChenStudy, SecondDerivativeOfFigure2) {
  ChenStudySpec spec;
  spec.deriv = 2;
  spec.orders = {2, 3};
  spec.ts_s = 0.0005;
  spec.window_s = 0.03;
  const ChenStudyResult r = RunChenStudy(spec);
  EXPECT_EQ(r.n, 60);
  EXPECT_NEAR(r.orders[0].measured.delay_s, 0.015, 0.0005);
  EXPECT_LT(std::abs(r.orders[1].measured.delay_s), 0.003);
}

TEST(ChenStudy, TracesHoldTheTruthAndEstimatesOnlyOnceTheWindowIsFull) {
  const ChenStudyResult r = RunChenStudy(ChenStudySpec{});
  ASSERT_EQ(r.samples(), 3001u);
  EXPECT_EQ(r.x1[0], -10.0);
  EXPECT_DOUBLE_EQ(r.truth[0], 350.0);  // ẋ1(0) = a(x2 − x1)
  EXPECT_EQ(r.measured, r.x1);          // no noise
  EXPECT_TRUE(std::isnan(r.orders[0].estimate[49]));   // 50 samples
  EXPECT_FALSE(std::isnan(r.orders[0].estimate[50]));  // 51 samples: the window is full
}

TEST(ChenStudy, NoiseIsSeededAndReachesTheEstimates) {
  ChenStudySpec spec;
  spec.noise_std = 0.01;
  const ChenStudyResult a = RunChenStudy(spec);
  const ChenStudyResult b = RunChenStudy(spec);
  EXPECT_EQ(a.measured, b.measured);
  EXPECT_NE(a.measured, a.x1);
  spec.seed = 2;
  EXPECT_NE(RunChenStudy(spec).measured, a.measured);
  EXPECT_GT(a.orders[1].measured.rms_error, RunChenStudy(ChenStudySpec{}).orders[1].measured.rms_error);
}

TEST(ChenStudy, CsvHasOneColumnPerOrderAndTheNoisySignal) {
  ChenStudySpec spec;
  spec.duration_s = 0.5;
  spec.noise_std = 0.01;
  const ChenStudyResult r = RunChenStudy(spec);
  const std::string csv = ::testing::TempDir() + "chen_study_test.csv";
  WriteChenStudyCsv(csv, spec, r);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t,x1,truth,y,M1,M2");
}

TEST(ChenStudy, RefusesABadSpecNamingTheField) {
  auto refused = [](auto change, const std::string& field) {
    ChenStudySpec spec;
    change(spec);
    try {
      spec.Validate();
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused([](ChenStudySpec& s) { s.deriv = 4; }, "deriv 4");
  refused([](ChenStudySpec& s) { s.orders = {0}; }, "order 0");
  refused([](ChenStudySpec& s) { s.orders.clear(); }, "orders");
  refused([](ChenStudySpec& s) { s.ts_s = 0.0; }, "ts_s 0");
  refused([](ChenStudySpec& s) { s.window_s = 0.0505; }, "window");
  refused([](ChenStudySpec& s) { s.duration_s = 0.05; }, "window_s 0.05");
  refused([](ChenStudySpec& s) { s.duration_s = 0.1; }, "duration_s 0.1");
  refused([](ChenStudySpec& s) { s.duration_s = 1e5; }, "duration_s 100000");
  refused([](ChenStudySpec& s) { s.noise_std = -1.0; }, "noise_std -1");
  ChenStudySpec partial;
  partial.duration_s = 3.0005;  // not a whole number of samples
  EXPECT_THROW(RunChenStudy(partial), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::analysis
