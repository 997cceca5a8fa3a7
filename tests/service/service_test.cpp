// The service skeleton's logging of DDS status events: what a user reads in a lab's log.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <optional>
#include <sstream>

#include "derivlab/service/service.h"

namespace derivlab::service {
namespace {

class ServiceEvents : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ::setenv("DERIVLAB_DOMAIN", "90", 1); }
  void SetUp() override {
    svc_.emplace(ServiceOptions{"svc-test", "test", 1.0, "", {}});
    sink_ = std::make_shared<spdlog::sinks::ostream_sink_st>(out_);
    sink_->set_pattern("%l: %v");
    svc_->log().sinks().push_back(sink_);
  }
  // The logger is the process's, by name: the next test must not write into this one's stream.
  void TearDown() override {
    auto& sinks = svc_->log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
    svc_.reset();
  }
  // The lines logged since the last call.
  std::string Logged() {
    std::string s = out_.str();
    out_.str("");
    return s;
  }
  std::ostringstream out_;
  std::shared_ptr<spdlog::sinks::ostream_sink_st> sink_;
  std::optional<Service> svc_;
};

TEST_F(ServiceEvents, APeerLostWhileRunningIsAWarningAndWhileStoppingIsInfo) {
  const auto on_event = svc_->LogEvents("estimate reader");
  Logged();
  on_event(dds::StatusEvent::kLivelinessLost, 1);
  EXPECT_EQ(Logged(), "warning: estimate reader: liveliness lost (total 1)\n");
  // A lab stops all its processes at once: writers that go away then are the stop itself.
  svc_->RequestStop();
  on_event(dds::StatusEvent::kLivelinessLost, 2);
  EXPECT_EQ(Logged(), "info: estimate reader: liveliness lost (total 2, while stopping)\n");
}

TEST_F(ServiceEvents, ADeadlineMissedWhileStoppingIsLoggedAtInfoNotAsAWarning) {
  const auto on_event = svc_->LogEvents("measurement writer");
  Logged();
  svc_->RequestStop();
  on_event(dds::StatusEvent::kOfferedDeadlineMissed, 3);
  EXPECT_EQ(Logged(), "info: measurement writer: offered deadline missed (total 3, while stopping)\n");
}

TEST_F(ServiceEvents, ADeadlineMissedWhileRunningIsAWarning) {
  const auto on_event = svc_->LogEvents("measurement reader");
  Logged();
  on_event(dds::StatusEvent::kRequestedDeadlineMissed, 1);
  EXPECT_EQ(Logged(), "warning: measurement reader: requested deadline missed (total 1)\n");
}

TEST_F(ServiceEvents, ALivelinessRegainedIsNeverAWarning) {
  const auto on_event = svc_->LogEvents("estimate reader");
  Logged();
  on_event(dds::StatusEvent::kLivelinessRegained, 1);
  EXPECT_EQ(Logged(), "info: estimate reader: liveliness regained (total 1)\n");
}

}  // namespace
}  // namespace derivlab::service
