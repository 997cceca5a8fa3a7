#include "derivlab/pendulum/diagnosis.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "derivlab/estimator/design.h"
#include "derivlab/estimator/streaming.h"

namespace derivlab::pendulum {
namespace {

const Trajectory& Side() {
  static const Trajectory tr = DesignTrajectory(PendulumParams{}, SideStepSpec());
  return tr;
}

/// Runs the open-loop side-step, feeds M = 2, T = 0.16 estimates into the diagnosis; `feed`
/// may alter or drop samples (return false to drop).
FaultReport RunSideStep(const PendulumFaults& faults, std::uint64_t seed,
                        SideStepDiagnosis** keep = nullptr,
                        const std::function<bool(int, double&, double&)>& feed = {}) {
  PlantConfig pc;
  pc.faults = faults;
  pc.sensors.seed = seed;
  pc.initial.t_s = -2.0;
  pc.initial.x_m = 0.6;
  static SideStepDiagnosis* last = nullptr;
  delete last;
  last = new SideStepDiagnosis(PendulumParams{}, Side(), pc.sensors, DiagnosisConfig{});
  SideStepDiagnosis& d = *last;
  if (keep) *keep = last;
  PendulumPlant plant(pc);
  estimator::StreamConfig sc{2, 160, 1e-3, estimator::EvalPoint::End()};
  estimator::StreamingEstimator ex(sc), ep(sc);
  for (int k = 0; k <= 2000; ++k) {
    const Measurement m = plant.Measure();
    double t = m.t_s, x = m.x_m;
    const bool keep_sample = !feed || feed(k, t, x);
    if (keep_sample) {
      const estimator::Estimate& a = ex.Update(t, x);
      const estimator::Estimate& b = ep.Update(t, m.phi_rad);
      if (a.ready() && b.ready()) d.Add(t, x, m.phi_rad, a.d[1], b.d[1], b.d[2]);
    }
    if (d.ReadyAt(m.t_s)) break;
    plant.Step(Side().CommandAt(m.t_s, 1e-3));
  }
  return d.Decide();
}

TEST(Diagnosis, PredictedNoiseOfR1IsTheVarianceGain) {
  const SensorSpec sensors;
  SideStepDiagnosis d(PendulumParams{}, Side(), sensors, DiagnosisConfig{});
  const estimator::Design d1(estimator::DesignSpec{1, 2, 160, 1e-3, estimator::EvalPoint::End()});
  EXPECT_NEAR(d.predicted_r1().predicted_noise_var, sensors.cart_noise_var_m2() * d1.NoiseGainExact(),
              1e-18);
  // r2's noise is dominated by (J/m)²·σ_φ²·gain of φ̂'' (M = j = 2).
  const estimator::Design d2(estimator::DesignSpec{2, 2, 160, 1e-3, estimator::EvalPoint::End()});
  const double main = 0.294 * 0.294 * sensors.angle_noise_var_rad2() * d2.NoiseGainExact();
  // (the other terms are small and partly anti-correlated with it)
  EXPECT_NEAR(d.predicted_r2().predicted_noise_var / main, 1.0, 0.2);
  EXPECT_GT(d.predicted_r2().var_threshold, d.predicted_r2().predicted_var);
}

TEST(Diagnosis, FaultFreeVariancesMatchThePrediction) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const FaultReport r = RunSideStep(PendulumFaults{}, seed);
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_EQ(r.kind, FaultKind::kNone) << r.reason;
    EXPECT_NEAR(r.r1.var / r.r1.predicted_var, 1.0, 0.2) << seed;
    EXPECT_GT(r.r2.var / r.r2.predicted_var, 0.6) << seed;
    EXPECT_LT(r.r2.var / r.r2.predicted_var, 1.7) << seed;
    EXPECT_NEAR(r.ex.var / r.ex.predicted_var, 1.0, 0.2) << seed;
    EXPECT_LT(r.r2.var, r.r2.var_threshold);
  }
}

TEST(Diagnosis, IsolatesEachSingleFaultOpenLoop) {
  PendulumFaults fa;
  fa.actuator_gain = 0.8;
  FaultReport r = RunSideStep(fa, 7);
  EXPECT_EQ(r.kind, FaultKind::kActuator) << r.reason;
  EXPECT_NEAR(r.estimate, 0.8, 0.01);
  EXPECT_NEAR(r.fa_hat_paper, 0.8, 0.08);  // eq. (43) as printed: within 10 %
  EXPECT_TRUE(r.r2.var_deviates);          // the paper's Fig. 3 signature
  PendulumFaults fx;
  fx.x_offset_m = 0.04;
  r = RunSideStep(fx, 7);
  EXPECT_EQ(r.kind, FaultKind::kXOffset) << r.reason;
  EXPECT_NEAR(r.estimate, 0.04, 1e-4);
  PendulumFaults fp;
  fp.phi_offset_rad = -0.03;
  r = RunSideStep(fp, 7);
  EXPECT_EQ(r.kind, FaultKind::kPhiOffset) << r.reason;
  EXPECT_NEAR(r.estimate, -0.03, 1e-3);
}

TEST(Diagnosis, BadSamplesAreCountedAndGapsReported) {
  SideStepDiagnosis* d = nullptr;
  // Corrupt a few samples in the interval: NaN cart value, then a duplicate timestamp.
  int dup = 0;
  const FaultReport r = RunSideStep(PendulumFaults{}, 3, &d, [&](int k, double& t, double& x) {
    if (k == 800) x = std::nan("");
    if (k == 900) {
      d->Add(t, x, 3.14, 0, 0, 0);  // the same instant twice
      ++dup;
    }
    return true;
  });
  EXPECT_EQ(dup, 1);
  EXPECT_GE(r.bad_samples, 2u);
  EXPECT_TRUE(r.valid);
  EXPECT_EQ(r.kind, FaultKind::kNone) << r.reason;
  // Dropping a third of the interval's samples: no decision, and it says why.
  const FaultReport r2 = RunSideStep(PendulumFaults{}, 3, nullptr,
                                     [](int k, double&, double&) { return k < 600 || k > 1100; });
  EXPECT_FALSE(r2.valid);
  EXPECT_NE(r2.reason.find("missing"), std::string::npos) << r2.reason;
  EXPECT_GT(r2.missing_samples, 400u);
}

TEST(Diagnosis, BadConfigNamesTheField) {
  DiagnosisConfig c;
  c.var_multiple = 0.5;
  try {
    SideStepDiagnosis d(PendulumParams{}, Side(), SensorSpec{}, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("var_multiple"), std::string::npos);
  }
  c = DiagnosisConfig{};
  c.window_s = 0.161;  // 161 intervals: no whole T/2 shift
  EXPECT_THROW(SideStepDiagnosis(PendulumParams{}, Side(), SensorSpec{}, c), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::pendulum
