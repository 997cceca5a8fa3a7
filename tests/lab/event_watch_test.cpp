// derivlab/lab/event_watch.h and `derivlab lab events`: the lab's events as a user and the
// deployment test read them. DDS on domain 41, loopback profile.
#include "derivlab/lab/event_watch.h"

#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "derivlab/dds/qos.h"

namespace derivlab::lab {
namespace {

constexpr int kDomain = 41;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

derivlab_msg_LabEvent Event(const char* source, std::uint64_t seq, derivlab_msg_LabEventKind kind,
                            const char* text) {
  derivlab_msg_LabEvent e{};
  msg::SetName(e.source, source);
  e.seq = seq;
  e.kind = kind;
  e.t_s = kNaN;
  e.value = kNaN;
  msg::SetName(e.text, text);
  return e;
}

TEST(HeardEvent, JsonNamesTheKindAndTheFieldsItDefines) {
  derivlab_msg_LabEvent ended = Event("controller", 7, derivlab_msg_EVENT_ENDED, "plant ended: rail hit");
  ended.code = 4;
  const auto j = ToJson(FromMsg(ended));
  EXPECT_EQ(j["source"], "controller");
  EXPECT_EQ(j["seq"], 7);
  EXPECT_EQ(j["kind"], "ended");
  EXPECT_EQ(j["code"], 4);
  EXPECT_TRUE(j["t_s"].is_null()) << "NaN plant time is null, not a number";
  EXPECT_EQ(j["text"], "plant ended: rail hit");

  derivlab_msg_LabEvent phase = Event("controller", 2, derivlab_msg_EVENT_PHASE, "swing-up");
  phase.mode = derivlab_msg_MODE_SWING_UP;
  phase.step = 2000;
  phase.t_s = 2.0;
  const auto p = ToJson(FromMsg(phase));
  EXPECT_EQ(p["kind"], "phase");
  EXPECT_EQ(p["mode"], "swing-up");
  EXPECT_EQ(p["step"], 2000);
  EXPECT_DOUBLE_EQ(p["t_s"].get<double>(), 2.0);

  derivlab_msg_LabEvent fault = Event("diagnosis", 1, derivlab_msg_EVENT_FAULT_REPORT, "actuator");
  fault.fault = derivlab_msg_FAULT_ACTUATOR;
  fault.value = 0.8;
  const auto f = ToJson(FromMsg(fault));
  EXPECT_EQ(f["fault"], "actuator");
  EXPECT_DOUBLE_EQ(f["value"].get<double>(), 0.8);
}

TEST(HeardEvent, TextSaysWhoWhatAndTheExitCode) {
  derivlab_msg_LabEvent e = Event("plant", 3, derivlab_msg_EVENT_ENDED, "MODE_STOP received");
  e.code = 0;
  e.t_s = 9.6;
  EXPECT_EQ(ToText(FromMsg(e)), "plant #3 ended (code 0) at t = 9.6 s: MODE_STOP received");
  EXPECT_STREQ(EventKindName(static_cast<derivlab_msg_LabEventKind>(99)), "unknown");
}

// A service publishing events, as service::EventWriter does (EventQos), on the test's domain.
class EventPublisher {
 public:
  EventPublisher() : participant_(kDomain), writer_(participant_, dds::EventQos()) {}
  void Publish(const derivlab_msg_LabEvent& e) { ASSERT_TRUE(writer_.Write(e)); }

 private:
  dds::Participant participant_;
  dds::Writer<derivlab_msg_LabEvent> writer_;
};

TEST(EventWatch, ALateWatchGetsTheEarlierEventsInOrderAndTheEnd) {
  EventPublisher svc;
  svc.Publish(Event("svc", 1, derivlab_msg_EVENT_PHASE, "first"));
  svc.Publish(Event("svc", 2, derivlab_msg_EVENT_FINISHED, "second"));
  EventWatch watch(kDomain);  // joins after the events were published
  derivlab_msg_LabEvent end = Event("svc", 3, derivlab_msg_EVENT_ENDED, "done");
  end.code = 0;
  svc.Publish(end);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (watch.Ended("svc") == nullptr && std::chrono::steady_clock::now() < give_up) watch.Wait(1.0);
  ASSERT_NE(watch.Ended("svc"), nullptr) << "no end heard within 60 s";
  ASSERT_EQ(watch.events().size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(watch.events()[i].seq, i + 1);
  EXPECT_EQ(watch.events()[0].text, "first");
  EXPECT_EQ(watch.Ended("other"), nullptr);
}

// `derivlab lab events ARGS` on the test's domain: exit code and output.
struct Cli {
  int code = -1;
  std::string out;
};
Cli LabEvents(const std::string& args) {
  const std::string cmd = "DERIVLAB_DOMAIN=" + std::to_string(kDomain) + " '" DERIVLAB_BIN_DIR "/derivlab' lab events " +
                          args + " 2>&1";
  Cli r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) r.out += buf;
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST(LabEventsCommand, PrintsEachEventAndFailsOnAServiceThatEndedBadly) {
  EventPublisher svc;
  svc.Publish(Event("ok-svc", 1, derivlab_msg_EVENT_ENDED, "finished normally"));
  derivlab_msg_LabEvent bad = Event("bad-svc", 1, derivlab_msg_EVENT_ENDED, "the plant stopped publishing");
  bad.code = 5;
  svc.Publish(bad);
  const Cli r = LabEvents("--until-ended ok-svc,bad-svc --timeout 60 --json");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("\"source\":\"ok-svc\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad-svc: ended with code 5: the plant stopped publishing"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("ok-svc: ended with code"), std::string::npos) << r.out;

  const Cli ok = LabEvents("--until-ended ok-svc --timeout 60");
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("ok-svc #1 ended (code 0): finished normally"), std::string::npos) << ok.out;
}

TEST(LabEventsCommand, NamesTheServicesThatHaveNotEndedAtTheTimeout) {
  const Cli r = LabEvents("--until-ended nobody-here --timeout 1");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("nobody-here: has not ended after 1 s"), std::string::npos) << r.out;
  EXPECT_EQ(LabEvents("--timeout -1").code, 2);
}

}  // namespace
}  // namespace derivlab::lab
