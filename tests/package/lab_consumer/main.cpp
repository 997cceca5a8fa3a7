// Uses the lab's components of the installed derivlab without opening any DDS traffic (no
// participant is created): a sensor-stream QoS preset and its deadline, a Measurement with its
// topic name, and the sample check that accepts it and refuses it once a value is NaN.
// Exit code 0 when all hold, 1 otherwise (each failure printed).
#include <cmath>
#include <cstdio>
#include <string_view>

#include <dds/dds.h>

#include "derivlab/dds/qos.h"
#include "derivlab/msg/topics.h"
#include "derivlab/msg/validate.h"

namespace {
int failures = 0;
void Expect(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAILED: %s\n", what);
    ++failures;
  }
}
}  // namespace

int main() {
  namespace dds = derivlab::dds;
  namespace msg = derivlab::msg;
  constexpr double kTs_s = 0.001;

  const dds::Qos qos = dds::SensorStreamQos(kTs_s);
  dds_duration_t deadline_ns = 0;
  Expect(dds_qget_deadline(qos.get(), &deadline_ns), "SensorStreamQos sets a deadline");
  Expect(std::abs(static_cast<double>(deadline_ns) - 1e9 * dds::StreamDeadlineS(kTs_s)) < 1.0,
         "its deadline is StreamDeadlineS(ts)");

  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "plant");
  m.seq = 7;
  m.ts_s = kTs_s;
  m.t_s = 7 * kTs_s;
  m.count = 1;
  msg::SetName(m.channels[0].name, "x1");
  m.channels[0].value = 0.25;
  Expect(std::string_view(dds::TopicTraits<derivlab_msg_Measurement>::kName) ==
             "derivlab/measurement",
         "the Measurement topic is derivlab/measurement");
  Expect(msg::Validate(m).ok(), "a well-formed Measurement is accepted");
  m.channels[0].value = NAN;
  const msg::SampleCheck nan = msg::Validate(m);
  Expect(nan.fault == msg::SampleFault::kNonFinite, "a NaN channel value is non-finite");
  Expect(msg::ValidateEnvelope(m).ok(), "the envelope of that Measurement is still fine");
  m.t_s = 9 * kTs_s;
  Expect(msg::ValidateEnvelope(m).fault == msg::SampleFault::kBadTime,
         "t_s far from seq*ts_s is a bad time");

  std::printf("derivlab lab consumer: deadline %.3f s, NaN refused as %s (%s), %d failures\n",
              static_cast<double>(deadline_ns) * 1e-9, msg::ToString(nan.fault), nan.field,
              failures);
  return failures == 0 ? 0 : 1;
}
