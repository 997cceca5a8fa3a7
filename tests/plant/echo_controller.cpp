// A stand-in controller process for derivlab-plant's lockstep tests: answers every measurement
// of plant "plant" with u = 0 (command source "ctl") until it is killed; the test kills it with
// SIGKILL to see how soon the plant notices. DDS domain from DERIVLAB_DOMAIN.
#include "derivlab/dds/qos.h"
#include "derivlab/dds/topic.h"
#include "derivlab/dds/waitset.h"
#include "derivlab/msg/topics.h"

int main() {
  using namespace derivlab;
  dds::Participant participant;
  dds::Reader<derivlab_msg_Measurement> meas(participant, dds::SensorStreamQos(1e-3, dds::Delivery::kLossless));
  dds::Writer<derivlab_msg_ControlCommand> commands(participant, dds::CommandQos(10.0));
  // A volatile command written before the plant's reader matched this writer would be lost.
  if (!commands.WaitForReaders(1, 60.0)) return 3;
  std::uint64_t seq = 0;
  dds::WaitSet ws(participant);
  ws.Attach(meas.condition(), [&] {
    meas.Take([&](const derivlab_msg_Measurement& m, const dds::SampleInfo& info) {
      if (!info.valid_data || msg::GetName(m.source) != "plant") return;
      derivlab_msg_ControlCommand c{};
      msg::SetName(c.source, "ctl");
      msg::SetName(c.plant, "plant");
      c.seq = ++seq;
      c.step = m.seq;
      c.t_s = m.t_s;
      c.mode = derivlab_msg_MODE_STABILIZE;
      c.pub_time_ns = dds::WallTimeNs();
      commands.Write(c);
    });
  });
  ws.Run();
  return 0;
}
