// PlantWatch: the plant's end events end its consumers; other sources and kinds do not.
// In one process on its own loopback DDS domain (91).
#include "derivlab/service/plant_watch.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <thread>

#include "derivlab/dds/qos.h"

namespace derivlab::service {
namespace {

derivlab_msg_LabEvent Event(const char* source, std::uint64_t seq, derivlab_msg_LabEventKind kind, const char* text) {
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, source);
  e.seq = seq;
  e.kind = kind;
  e.code = 1;
  msg::SetName(e.text, text);
  return e;
}

// Ended() until it says something or 10 s passed.
std::optional<PlantEnd> WaitEnded(PlantWatch& watch, const dds::StatusCounters& counters, double timeout_s = 10.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (auto e = watch.Ended(counters)) return e;
    if (std::chrono::steady_clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

TEST(PlantWatch, ThePlantsRailHitEndsItsConsumerAndOtherEventsDoNot) {
  ::setenv("DERIVLAB_DOMAIN", "91", 1);
  Service svc({"plant-watch-test", "test", 1.0, "", {}});
  PlantWatch watch(svc, "plant-a");
  dds::StatusCounters counters;  // a measurement reader that never matched a writer
  dds::Writer<derivlab_msg_LabEvent> events(svc.participant(), dds::EventQos());
  ASSERT_TRUE(events.Write(Event("plant-b", 1, derivlab_msg_EVENT_RAIL_HIT, "another plant's rail hit")));
  ASSERT_TRUE(events.Write(Event("plant-a", 1, derivlab_msg_EVENT_PHASE, "not an end")));
  EXPECT_FALSE(WaitEnded(watch, counters, 0.5).has_value());
  ASSERT_TRUE(events.Write(Event("plant-a", 2, derivlab_msg_EVENT_RAIL_HIT, "cart hit the rail at t = 4.3 s")));
  const auto ended = WaitEnded(watch, counters);
  ASSERT_TRUE(ended.has_value());
  EXPECT_EQ(ended->reason, EndReason::kPeerEnded);
  EXPECT_EQ(ended->why, "the plant plant-a ended the experiment (rail hit): cart hit the rail at t = 4.3 s");
}

TEST(PlantWatch, ThePlantsEndedEventNamesItsCode) {
  ::setenv("DERIVLAB_DOMAIN", "91", 1);
  Service svc({"plant-watch-ended", "test", 1.0, "", {}});
  PlantWatch watch(svc, "plant-c");
  dds::StatusCounters counters;
  dds::Writer<derivlab_msg_LabEvent> events(svc.participant(), dds::EventQos());
  ASSERT_TRUE(events.Write(Event("plant-c", 1, derivlab_msg_EVENT_ENDED, "ended (failed): rail")));
  const auto ended = WaitEnded(watch, counters);
  ASSERT_TRUE(ended.has_value());
  EXPECT_EQ(ended->why, "the plant plant-c ended the experiment (ended, code 1): ended (failed): rail");
}

TEST(PlantWatch, AMeasurementWriterNotMatchedAnyMoreIsALostPlant) {
  ::setenv("DERIVLAB_DOMAIN", "91", 1);
  Service svc({"plant-watch-lost", "test", 1.0, "", {}});
  PlantWatch watch(svc, "plant-d");
  dds::StatusCounters counters;
  counters.matched_total = 1;  // as the reader's listener leaves them when its writer was deleted
  counters.matched = 0;
  const auto ended = watch.Ended(counters);
  ASSERT_TRUE(ended.has_value());
  EXPECT_EQ(ended->reason, EndReason::kPeerLost);
  EXPECT_NE(ended->why.find("the plant's measurement writer is not matched any more"), std::string::npos);
}

}  // namespace
}  // namespace derivlab::service
