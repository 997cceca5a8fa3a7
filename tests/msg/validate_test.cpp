// derivlab/msg/validate.h: each message type's check, one test per reason, starting from a
// sample a service would accept and breaking one field.
#include "derivlab/msg/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace derivlab::msg {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

#define EXPECT_FAULT(check, reason, name)                      \
  do {                                                         \
    const SampleCheck c_ = (check);                            \
    EXPECT_EQ(c_.fault, SampleFault::reason) << c_.field;      \
    EXPECT_EQ(std::string(c_.field), name);                    \
  } while (0)

derivlab_msg_Measurement GoodMeasurement() {
  derivlab_msg_Measurement m{};
  SetName(m.source, "chen");
  m.seq = 250;
  m.ts_s = 0.001;
  m.t_s = 0.25;
  m.pub_time_ns = 1'700'000'000'000'000'000LL;
  m.count = 2;
  SetName(m.channels[0].name, "x1");
  m.channels[0].value = 0.5;
  SetName(m.channels[1].name, "x2");
  m.channels[1].value = -0.5;
  return m;
}

TEST(SampleFaultNames, EveryReasonHasItsWord) {
  EXPECT_STREQ(ToString(SampleFault::kNone), "none");
  EXPECT_STREQ(ToString(SampleFault::kNonFinite), "non-finite");
  EXPECT_STREQ(ToString(SampleFault::kBadTime), "bad time");
  EXPECT_STREQ(ToString(SampleFault::kOutOfRange), "out of range");
  EXPECT_STREQ(ToString(SampleFault::kUnknownId), "unknown id");
}

TEST(ValidateMeasurement, AGoodSampleIsAccepted) {
  EXPECT_TRUE(Validate(GoodMeasurement()).ok());
  auto m = GoodMeasurement();
  m.seq = 0;
  m.t_s = 0;
  m.pub_time_ns = 0;  // not stamped
  EXPECT_TRUE(Validate(m).ok());
}

TEST(ValidateMeasurement, NonFiniteValueOrTime) {
  auto m = GoodMeasurement();
  m.channels[1].value = kNaN;
  EXPECT_FAULT(Validate(m), kNonFinite, "channels[].value");
  EXPECT_TRUE(ValidateEnvelope(m).ok()) << "the envelope leaves the values to the receiver";
  m.channels[1].value = -kInf;
  EXPECT_FAULT(Validate(m), kNonFinite, "channels[].value");
  m = GoodMeasurement();
  m.t_s = kNaN;
  EXPECT_FAULT(ValidateEnvelope(m), kNonFinite, "t_s");
  m = GoodMeasurement();
  m.ts_s = kInf;
  EXPECT_FAULT(Validate(m), kNonFinite, "ts_s");
}

TEST(ValidateMeasurement, BadTime) {
  auto m = GoodMeasurement();
  m.t_s = 1e12;  // huge
  m.seq = 1'000'000'000'000'000ULL;
  EXPECT_FAULT(Validate(m), kBadTime, "t_s");
  m = GoodMeasurement();
  m.t_s = 0.2;  // not seq * ts_s: earlier than sample 250
  EXPECT_FAULT(Validate(m), kBadTime, "t_s");
  m = GoodMeasurement();
  m.seq = 0;
  m.t_s = -0.0005;
  EXPECT_FAULT(Validate(m), kBadTime, "t_s");
  m = GoodMeasurement();
  m.ts_s = 0;
  EXPECT_FAULT(Validate(m), kBadTime, "ts_s");
  m = GoodMeasurement();
  m.pub_time_ns = -5;
  EXPECT_FAULT(Validate(m), kBadTime, "pub_time_ns");
}

// A recorded log's times are its own (jitter, drift, gaps against the median spacing): only
// their range is judged; a simulated plant's stay on the grid.
TEST(ValidateMeasurement, LoggedClockKeepsTheLogsTimes) {
  auto m = GoodMeasurement();
  m.t_s = 0.2;  // not seq * ts_s
  EXPECT_FAULT(Validate(m), kBadTime, "t_s");
  EXPECT_FAULT(Validate(m, SampleClock::kGrid), kBadTime, "t_s");
  EXPECT_TRUE(Validate(m, SampleClock::kLogged).ok());
  EXPECT_TRUE(ValidateEnvelope(m, SampleClock::kLogged).ok());
  m.t_s = -0.0005;
  EXPECT_FAULT(Validate(m, SampleClock::kLogged), kBadTime, "t_s");
  m.t_s = 1735689600.123;  // an epoch timestamp: the plant publishes it after the log's first
  EXPECT_FAULT(Validate(m, SampleClock::kLogged), kBadTime, "t_s");
  m.t_s = kNaN;
  EXPECT_FAULT(Validate(m, SampleClock::kLogged), kNonFinite, "t_s");
  m = GoodMeasurement();
  m.ts_s = 0;
  EXPECT_FAULT(Validate(m, SampleClock::kLogged), kBadTime, "ts_s");
  m = GoodMeasurement();
  m.channels[0].value = kNaN;
  EXPECT_FAULT(Validate(m, SampleClock::kLogged), kNonFinite, "channels[].value");
}

TEST(ValidateMeasurement, OutOfRange) {
  auto m = GoodMeasurement();
  m.count = derivlab_msg_MAX_CHANNELS + 1;
  EXPECT_FAULT(Validate(m), kOutOfRange, "count");
  m = GoodMeasurement();
  SetName(m.channels[1].name, "x1");  // one channel twice
  EXPECT_FAULT(Validate(m), kOutOfRange, "channels[].name");
}

TEST(ValidateMeasurement, UnknownId) {
  auto m = GoodMeasurement();
  m.source[0] = '\0';
  EXPECT_FAULT(Validate(m), kUnknownId, "source");
  m = GoodMeasurement();
  m.channels[0].name[0] = '\0';
  EXPECT_FAULT(ValidateEnvelope(m), kUnknownId, "channels[].name");
}

derivlab_msg_GroundTruth GoodTruth() {
  derivlab_msg_GroundTruth g{};
  SetName(g.source, "chen");
  g.seq = 10;
  g.t_s = 0.01;
  g.count = 1;
  SetName(g.channels[0].name, "x1");
  g.channels[0].count = derivlab_msg_MAX_TRUTH_DERIV + 1;
  for (double& d : g.channels[0].d) d = 1.0;
  return g;
}

TEST(ValidateGroundTruth, EveryReason) {
  EXPECT_TRUE(Validate(GoodTruth()).ok());
  auto g = GoodTruth();
  g.channels[0].d[3] = kNaN;
  EXPECT_FAULT(Validate(g), kNonFinite, "channels[].d");
  g = GoodTruth();
  g.channels[0].count = 2;
  g.channels[0].d[3] = kNaN;  // beyond count: not carried
  EXPECT_TRUE(Validate(g).ok());
  g = GoodTruth();
  g.t_s = -1;
  EXPECT_FAULT(Validate(g), kBadTime, "t_s");
  g.t_s = kInf;
  EXPECT_FAULT(Validate(g), kNonFinite, "t_s");
  g = GoodTruth();
  g.count = 9;
  EXPECT_FAULT(Validate(g), kOutOfRange, "count");
  g = GoodTruth();
  g.channels[0].count = derivlab_msg_MAX_TRUTH_DERIV + 2;
  EXPECT_FAULT(Validate(g), kOutOfRange, "channels[].count");
  g = GoodTruth();
  g.source[0] = '\0';
  EXPECT_FAULT(Validate(g), kUnknownId, "source");
  g = GoodTruth();
  g.channels[0].name[0] = '\0';
  EXPECT_FAULT(Validate(g), kUnknownId, "channels[].name");
}

derivlab_msg_Estimate GoodEstimate() {
  derivlab_msg_Estimate e{};
  SetName(e.variant_id, "v1");
  SetName(e.channel, "x1");
  SetName(e.estimator, "est");
  SetName(e.source, "chen");
  e.seq = 7;
  e.source_seq = 100;
  e.sample_t_s = 0.1;
  e.eval_t_s = 0.075;
  e.deriv = 1;
  e.order = 2;
  e.window_s = 0.05;
  e.eval_offset_s = 0.025;
  e.d[0] = 1;
  e.d[1] = 2;
  e.d[2] = 3;
  for (int k = 3; k <= derivlab_msg_MAX_ORDER; ++k) e.d[k] = kNaN;  // beyond the order
  e.value = 2;
  e.predicted_delay_s = 0.0;
  e.predicted_std = 0.01;
  e.status = derivlab_msg_ESTIMATE_READY;
  return e;
}

TEST(ValidateEstimate, AGoodOneAndARejectedOneWithoutValuesAreAccepted) {
  EXPECT_TRUE(Validate(GoodEstimate()).ok());
  auto e = GoodEstimate();
  e.status = derivlab_msg_ESTIMATE_REJECTED;
  e.reject_reason = derivlab_msg_REJECT_NON_FINITE;
  for (double& d : e.d) d = kNaN;
  e.value = kNaN;
  EXPECT_TRUE(Validate(e).ok());
}

TEST(ValidateEstimate, NonFinite) {
  auto e = GoodEstimate();
  e.d[2] = kNaN;
  EXPECT_FAULT(Validate(e), kNonFinite, "d");
  e = GoodEstimate();
  e.value = kInf;
  EXPECT_FAULT(Validate(e), kNonFinite, "value");
  e = GoodEstimate();
  e.predicted_std = kInf;
  EXPECT_FAULT(Validate(e), kNonFinite, "predicted_std");
  e = GoodEstimate();
  e.predicted_std = kNaN;  // least squares always has a prediction
  EXPECT_FAULT(Validate(e), kNonFinite, "predicted_std");
  e.family = derivlab_msg_FAMILY_LEVANT;  // the family without one
  e.predicted_delay_s = kNaN;
  EXPECT_TRUE(Validate(e).ok());
  e.params.lipschitz = kNaN;
  EXPECT_FAULT(Validate(e), kNonFinite, "params.lipschitz");
  e = GoodEstimate();
  e.family = derivlab_msg_FAMILY_KALMAN;
  e.params.q = kInf;
  EXPECT_FAULT(Validate(e), kNonFinite, "params.q");
  e = GoodEstimate();
  e.family = static_cast<derivlab_msg_DifferentiatorFamily>(9);
  EXPECT_FAULT(Validate(e), kOutOfRange, "family");
  e = GoodEstimate();
  e.family = derivlab_msg_FAMILY_KALMAN;
  e.window_s = 0.0;  // a recursive family has no window
  EXPECT_TRUE(Validate(e).ok());
  e.family = derivlab_msg_FAMILY_LS;
  EXPECT_FALSE(Validate(e).ok()) << "least squares needs its window";
  e = GoodEstimate();
  e.status = derivlab_msg_ESTIMATE_DEGRADED;
  e.eval_t_s = kNaN;
  EXPECT_FAULT(Validate(e), kNonFinite, "eval_t_s");
}

TEST(ValidateEstimate, BadTime) {
  auto e = GoodEstimate();
  e.sample_t_s = 1e9;
  EXPECT_FAULT(Validate(e), kBadTime, "sample_t_s");
  e = GoodEstimate();
  e.window_s = 0;
  EXPECT_FAULT(Validate(e), kBadTime, "window_s");
  e = GoodEstimate();
  e.pub_time_ns = -1;
  EXPECT_FAULT(Validate(e), kBadTime, "pub_time_ns");
}

TEST(ValidateEstimate, OutOfRange) {
  auto e = GoodEstimate();
  e.order = derivlab_msg_MAX_ORDER + 1;
  EXPECT_FAULT(Validate(e), kOutOfRange, "order");
  e = GoodEstimate();
  e.deriv = 3;  // above order 2
  EXPECT_FAULT(Validate(e), kOutOfRange, "deriv");
  e = GoodEstimate();
  e.status = static_cast<derivlab_msg_EstimateStatus>(17);
  EXPECT_FAULT(Validate(e), kOutOfRange, "status");
  e = GoodEstimate();
  e.reject_reason = static_cast<derivlab_msg_RejectReason>(-1);
  EXPECT_FAULT(Validate(e), kOutOfRange, "reject_reason");
}

TEST(ValidateEstimate, UnknownId) {
  auto e = GoodEstimate();
  e.variant_id[0] = '\0';
  EXPECT_FAULT(Validate(e), kUnknownId, "variant_id");
  e = GoodEstimate();
  e.channel[0] = '\0';
  EXPECT_FAULT(Validate(e), kUnknownId, "channel");
  e = GoodEstimate();
  e.source[0] = '\0';
  EXPECT_FAULT(Validate(e), kUnknownId, "source");
}

derivlab_msg_EstimatorControl GoodControl() {
  derivlab_msg_EstimatorControl c{};
  SetName(c.variant_id, "v2");
  c.action = derivlab_msg_CONTROL_ADD;
  SetName(c.estimator, "est");
  SetName(c.channel, "x1");
  c.deriv = 1;
  c.order = 2;
  c.window_s = 0.05;
  return c;
}

TEST(ValidateEstimatorControl, EveryReason) {
  EXPECT_TRUE(Validate(GoodControl()).ok());
  auto c = GoodControl();
  c.action = derivlab_msg_CONTROL_CHANGE;
  c.estimator[0] = c.channel[0] = '\0';  // keep / whichever host
  c.deriv = c.order = -1;
  c.window_s = 0;
  EXPECT_TRUE(Validate(c).ok());
  c = GoodControl();
  c.window_s = kNaN;
  EXPECT_FAULT(Validate(c), kNonFinite, "window_s");
  c = GoodControl();
  c.window_s = 1e6;
  EXPECT_FAULT(Validate(c), kBadTime, "window_s");
  c = GoodControl();
  c.pub_time_ns = -1;
  EXPECT_FAULT(Validate(c), kBadTime, "pub_time_ns");
  c = GoodControl();
  c.order = derivlab_msg_MAX_ORDER + 1;
  EXPECT_FAULT(Validate(c), kOutOfRange, "order");
  c = GoodControl();
  c.deriv = -2;
  EXPECT_FAULT(Validate(c), kOutOfRange, "deriv");
  c = GoodControl();
  c.action = static_cast<derivlab_msg_ControlAction>(3);
  EXPECT_FAULT(Validate(c), kOutOfRange, "action");
  c = GoodControl();
  c.variant_id[0] = '\0';
  EXPECT_FAULT(Validate(c), kUnknownId, "variant_id");
  c = GoodControl();
  c.channel[0] = '\0';
  EXPECT_FAULT(Validate(c), kUnknownId, "channel");
  c = GoodControl();
  c.estimator[0] = '\0';
  EXPECT_FAULT(Validate(c), kUnknownId, "estimator");
}

derivlab_msg_ControlCommand GoodCommand() {
  derivlab_msg_ControlCommand c{};
  SetName(c.source, "ctrl");
  SetName(c.plant, "pendulum");
  c.seq = 3;
  c.step = 3;
  c.t_s = 0.003;
  c.u = 0.1;
  c.u_dot = -1;
  c.mode = derivlab_msg_MODE_STABILIZE;
  return c;
}

TEST(ValidateControlCommand, EveryReason) {
  EXPECT_TRUE(Validate(GoodCommand()).ok());
  auto c = GoodCommand();
  c.u = kNaN;
  EXPECT_FAULT(Validate(c), kNonFinite, "u");
  EXPECT_TRUE(ValidateEnvelope(c).ok()) << "the envelope leaves the input to the plant";
  c = GoodCommand();
  c.u_dot = kInf;
  EXPECT_FAULT(Validate(c), kNonFinite, "u_dot");
  c = GoodCommand();
  c.t_s = -0.5;
  EXPECT_FAULT(ValidateEnvelope(c), kBadTime, "t_s");
  c.t_s = 1e30;
  EXPECT_FAULT(ValidateEnvelope(c), kBadTime, "t_s");
  c = GoodCommand();
  c.mode = static_cast<derivlab_msg_ControlMode>(9);
  EXPECT_FAULT(ValidateEnvelope(c), kOutOfRange, "mode");
  c = GoodCommand();
  c.plant[0] = '\0';
  EXPECT_FAULT(ValidateEnvelope(c), kUnknownId, "plant");
  c = GoodCommand();
  c.source[0] = '\0';
  EXPECT_FAULT(ValidateEnvelope(c), kUnknownId, "source");
}

derivlab_msg_FaultReport GoodReport() {
  derivlab_msg_FaultReport r{};
  SetName(r.source, "diag");
  r.seq = 1;
  r.kind = derivlab_msg_FAULT_ACTUATOR;
  r.estimate = 0.8;
  r.r1_var = kNaN;  // statistics are reported as computed
  r.decision_t_s = 3.2;
  return r;
}

TEST(ValidateFaultReport, EveryReason) {
  EXPECT_TRUE(Validate(GoodReport()).ok());
  auto r = GoodReport();
  r.kind = derivlab_msg_FAULT_NONE;
  r.estimate = kNaN;  // no fault: no size
  EXPECT_TRUE(Validate(r).ok());
  r = GoodReport();
  r.estimate = kNaN;
  EXPECT_FAULT(Validate(r), kNonFinite, "estimate");
  r = GoodReport();
  r.decision_t_s = -0.22;  // scenario time, before its origin
  EXPECT_TRUE(Validate(r).ok());
  r.decision_t_s = 1e12;
  EXPECT_FAULT(Validate(r), kBadTime, "decision_t_s");
  r.decision_t_s = kNaN;
  EXPECT_FAULT(Validate(r), kNonFinite, "decision_t_s");
  r = GoodReport();
  r.kind = static_cast<derivlab_msg_FaultKind>(4);
  EXPECT_FAULT(Validate(r), kOutOfRange, "kind");
  r = GoodReport();
  r.source[0] = '\0';
  EXPECT_FAULT(Validate(r), kUnknownId, "source");
}

TEST(ValidateServiceHealth, EveryReason) {
  derivlab_msg_ServiceHealth good{};
  SetName(good.service, "est");
  SetName(good.kind, "estimator");
  good.state = derivlab_msg_SERVICE_RUNNING;
  good.uptime_s = 2.5;
  EXPECT_TRUE(Validate(good).ok());
  auto h = good;
  h.uptime_s = kNaN;
  EXPECT_FAULT(Validate(h), kNonFinite, "uptime_s");
  h = good;
  h.uptime_s = -1;
  EXPECT_FAULT(Validate(h), kBadTime, "uptime_s");
  h = good;
  h.state = static_cast<derivlab_msg_ServiceState>(4);
  EXPECT_FAULT(Validate(h), kOutOfRange, "state");
  h = good;
  h.service[0] = '\0';
  EXPECT_FAULT(Validate(h), kUnknownId, "service");
  h = good;
  h.kind[0] = '\0';
  EXPECT_FAULT(Validate(h), kUnknownId, "kind");
}

// A sample may carry any 32-bit value in an enum field, also one outside the C++
// enumeration's range (loading that as the enum is undefined): each is refused by its raw value
// (the sanitized build of this test checks that no such load happens).
template <class E>
void SetRaw(E& field, std::int32_t v) {
  static_assert(sizeof field == sizeof v);
  std::memcpy(&field, &v, sizeof v);
}

TEST(ValidateEnums, AValueFarOutsideItsEnumerationIsRefusedByItsRawValue) {
  for (const std::int32_t v : {1000, -1, 0x7fffffff}) {
    auto e = GoodEstimate();
    SetRaw(e.status, v);
    EXPECT_FAULT(Validate(e), kOutOfRange, "status");
    e = GoodEstimate();
    SetRaw(e.reject_reason, v);
    EXPECT_FAULT(Validate(e), kOutOfRange, "reject_reason");
    e = GoodEstimate();
    SetRaw(e.family, v);
    EXPECT_FAULT(Validate(e), kOutOfRange, "family");
    auto c = GoodControl();
    SetRaw(c.action, v);
    EXPECT_FAULT(Validate(c), kOutOfRange, "action");
    auto u = GoodCommand();
    SetRaw(u.mode, v);
    EXPECT_FAULT(Validate(u), kOutOfRange, "mode");
    auto r = GoodReport();
    SetRaw(r.kind, v);
    EXPECT_FAULT(Validate(r), kOutOfRange, "kind");
    derivlab_msg_ServiceHealth h{};
    SetName(h.service, "est");
    SetName(h.kind, "estimator");
    h.uptime_s = 1;
    SetRaw(h.state, v);
    EXPECT_FAULT(Validate(h), kOutOfRange, "state");
  }
}

}  // namespace
}  // namespace derivlab::msg
