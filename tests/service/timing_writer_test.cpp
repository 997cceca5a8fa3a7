// TimingWriter: a service's timing figures are in its log AND on the TimingStats topic.
#include "derivlab/service/timing_writer.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>

#include "derivlab/dds/qos.h"
#include "derivlab/dds/waitset.h"

namespace derivlab::service {
namespace {

TEST(TimingWriter, LogsTheSummaryAndPublishesTheFigures) {
  ::setenv("DERIVLAB_DOMAIN", "92", 1);  // a domain of its own
  Service svc(ServiceOptions{"timing-test", "test", 1.0, "", {}});
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_st>(out);
  sink->set_pattern("%l: %v");
  svc.log().sinks().push_back(sink);
  dds::Reader<derivlab_msg_TimingStats> reader(svc.participant(), dds::EventQos());
  TimingWriter timing(svc);
  monitor::LatencyStats s;
  for (int i = 1; i <= 1000; ++i) s.Add(i * 1e-3);
  monitor::TimingFigures f = monitor::FiguresOf("command_age", "steps", 1e-3, s);
  f.steps = {990, 9, 1, 0};
  timing.Publish(f);
  auto& sinks = svc.log().sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
  EXPECT_EQ(out.str(), "info: " + f.Summary() + "\n");

  bool got = false;
  derivlab_msg_TimingStats t{};
  dds::WaitSet ws(svc.participant());
  ws.Attach(reader.condition(), [&] {
    reader.Take([&](const derivlab_msg_TimingStats& x, const dds::SampleInfo& i) {
      if (i.valid_data && msg::GetName(x.source) == "timing-test") {
        t = x;
        got = true;
      }
    });
  });
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!got && std::chrono::steady_clock::now() < end) ws.WaitOnce(0.1);
  ASSERT_TRUE(got);
  EXPECT_EQ(msg::GetName(t.quantity), "command_age");
  EXPECT_EQ(msg::GetName(t.unit), "steps");
  EXPECT_EQ(t.count, 1000u);
  EXPECT_NEAR(t.p50, 500.0, 1e-6);
  EXPECT_NEAR(t.p999, 999.0, 1e-6);
  EXPECT_NEAR(t.max, 1000.0, 1e-6);
  EXPECT_EQ(t.steps_own, 990u);
  EXPECT_EQ(t.steps_planned, 9u);
  EXPECT_EQ(t.steps_held, 1u);
  EXPECT_EQ(t.steps_zero, 0u);
  EXPECT_GT(t.pub_time_ns, 0);
}

}  // namespace
}  // namespace derivlab::service
