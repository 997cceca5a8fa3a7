// EventWriter: a service's event is in its log as before AND on the LabEvent topic.
#include "derivlab/service/event_writer.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/waitset.h"

namespace derivlab::service {
namespace {

// A service of its own (domain 90) whose log lines, formatted by `pattern`, go to `out`, and
// a LabEvent reader on its participant.
struct Fixture {
  explicit Fixture(const std::string& name, const char* pattern)
      : svc((::setenv("DERIVLAB_DOMAIN", "90", 1), ServiceOptions{name, "test", 1.0, "", {}})),
        sink(std::make_shared<spdlog::sinks::ostream_sink_st>(out)),
        reader(svc.participant(), dds::EventQos()) {
    sink->set_pattern(pattern);
    svc.log().sinks().push_back(sink);
  }
  // The logger is the process's, by name: the next test must not write into this one's stream.
  ~Fixture() {
    auto& sinks = svc.log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
  }
  // The events of this service heard within 10 s, until `count` arrived, by seq.
  std::vector<derivlab_msg_LabEvent> Heard(std::size_t count) {
    std::vector<derivlab_msg_LabEvent> got;
    dds::WaitSet ws(svc.participant());
    ws.Attach(reader.condition(), [&] {
      reader.Take([&](const derivlab_msg_LabEvent& e, const dds::SampleInfo& i) {
        if (i.valid_data && msg::GetName(e.source) == svc.name()) got.push_back(e);
      });
    });
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (got.size() < count && std::chrono::steady_clock::now() < end) ws.WaitOnce(0.1);
    std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.seq < b.seq; });
    return got;
  }
  Service svc;
  std::ostringstream out;
  std::shared_ptr<spdlog::sinks::ostream_sink_st> sink;
  dds::Reader<derivlab_msg_LabEvent> reader;
};

TEST(EventWriter, LogsTheTextAtItsLevelAndPublishesTheEvent) {
  Fixture fx("ev-test", "%l: %v");
  EventWriter events(fx.svc);
  EventFields f{derivlab_msg_EVENT_RAIL_HIT};
  f.t_s = 1.25;
  f.step = 1250;
  f.value = 0.81;
  events.Publish(spdlog::level::err, f, "cart hit the rail: experiment stopped");
  events.Publish(spdlog::level::info, {derivlab_msg_EVENT_FINISHED}, "finished");
  EXPECT_EQ(events.published(), 2u);
  EXPECT_EQ(fx.out.str(), "error: cart hit the rail: experiment stopped\ninfo: finished\n");
  const auto got = fx.Heard(2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].seq, 1u);
  EXPECT_EQ(got[0].kind, derivlab_msg_EVENT_RAIL_HIT);
  EXPECT_DOUBLE_EQ(got[0].t_s, 1.25);
  EXPECT_EQ(got[0].step, 1250u);
  EXPECT_DOUBLE_EQ(got[0].value, 0.81);
  EXPECT_EQ(msg::GetName(got[0].text), "cart hit the rail: experiment stopped");
  EXPECT_EQ(got[1].seq, 2u);
  EXPECT_EQ(got[1].kind, derivlab_msg_EVENT_FINISHED);
  EXPECT_TRUE(std::isnan(got[1].t_s)) << "no plant time given";
  EXPECT_GT(got[1].pub_time_ns, 0);
}

TEST(EventWriter, CutsALongTextToTheTopicsBoundButLogsAllOfIt) {
  Fixture fx("ev-long", "%v");
  EventWriter events(fx.svc);
  const std::string text(300, 'a');
  events.Publish(spdlog::level::warn, {derivlab_msg_EVENT_SAFE_STOP}, text);
  EXPECT_EQ(fx.out.str(), text + "\n");
  const auto got = fx.Heard(1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(msg::GetName(got[0].text), std::string(255, 'a'));
}

TEST(EventWriter, EndedPublishesTheExitCodeAndWhyAndReturnsTheCode) {
  Fixture fx("ev-ended", "%l: %v");
  EventWriter events(fx.svc);
  const int code = events.Ended(EndReason::kPeerLost, "the plant's measurement writer lost its liveliness", 2.5);
  EXPECT_EQ(code, 5);
  EXPECT_EQ(fx.out.str(), "error: ended (peer lost): the plant's measurement writer lost its liveliness\n");
  const auto got = fx.Heard(1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].kind, derivlab_msg_EVENT_ENDED);
  EXPECT_EQ(got[0].code, 5);
  EXPECT_DOUBLE_EQ(got[0].t_s, 2.5);
  EXPECT_EQ(msg::GetName(got[0].text), "ended (peer lost): the plant's measurement writer lost its liveliness");
}

TEST(EventWriter, EndedCompletedIsLoggedAtInfoWithCodeZero) {
  Fixture fx("ev-done", "%l: %v");
  EventWriter events(fx.svc);
  EXPECT_EQ(events.Ended(EndReason::kCompleted, "report published"), 0);
  EXPECT_EQ(fx.out.str(), "info: ended (completed): report published\n");
}

}  // namespace
}  // namespace derivlab::service
