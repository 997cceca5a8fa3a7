// derivlab/monitor/settings.h: derivlab-monitor's config file, validated once; every refusal
// names the file, the field and the value.
#include "derivlab/monitor/settings.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "derivlab/config/textproto.h"

namespace derivlab::monitor {
namespace {

namespace fs = std::filesystem;

// This test's monitor.textproto.
std::string ConfigPath() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() /
                       ("derivlab-monitor-settings-" + std::to_string(getpid()) + "-" + info->name());
  fs::create_directories(dir);
  return (dir / "monitor.textproto").string();
}

// Writes `text` as this test's monitor.textproto and returns its path.
std::string WriteConfig(const std::string& text) {
  const std::string p = ConfigPath();
  std::ofstream(p) << text;
  return p;
}

// The message LoadMonitorSettings refuses `text` with.
std::string Refusal(const std::string& text) {
  try {
    LoadMonitorSettings(WriteConfig(text));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

TEST(LoadMonitorSettings, TheDeployedConfigLoadsWithItsValues) {
  const MonitorSettings s = LoadMonitorSettings(DERIVLAB_SOURCE_DIR "/deploy/config/monitor-chen.textproto");
  EXPECT_EQ(s.name, "monitor");
  EXPECT_DOUBLE_EQ(s.ts_s, 0.001);
  EXPECT_EQ(s.source, "chen");
  EXPECT_DOUBLE_EQ(s.monitor.tracker.delay_window_s, 2.0);
  EXPECT_DOUBLE_EQ(s.monitor.tracker.delay_search_min_s, -0.1);
  EXPECT_DOUBLE_EQ(s.monitor.tracker.delay_search_max_s, 0.5);
  EXPECT_DOUBLE_EQ(s.monitor.tracker.record_s, 20.0);
  EXPECT_DOUBLE_EQ(s.plot_last_s, 0.5);
  EXPECT_NO_THROW(s.monitor.Validate());
}

TEST(LoadMonitorSettings, UnsetFieldsKeepTheirDefaults) {
  const MonitorSettings s = LoadMonitorSettings(WriteConfig("ts_s: 0.01\n"));
  const MonitorSettings d;
  EXPECT_EQ(s.name, d.name);
  EXPECT_DOUBLE_EQ(s.ts_s, 0.01);
  EXPECT_EQ(s.print_table, d.print_table);
  EXPECT_EQ(s.plots, d.plots);
  EXPECT_DOUBLE_EQ(s.health_period_s, d.health_period_s);
  EXPECT_DOUBLE_EQ(s.liveliness_timeout_s, d.liveliness_timeout_s);
  EXPECT_DOUBLE_EQ(s.monitor.tracker.delay_window_s, TrackerConfig{}.delay_window_s);
  EXPECT_EQ(s.monitor.tracker.latency_max_exact, 16384u);
  const MonitorSettings off = LoadMonitorSettings(WriteConfig("ts_s: 0.01 plots: false print_table: false\n"));
  EXPECT_FALSE(off.plots);
  EXPECT_FALSE(off.print_table);
}

TEST(LoadMonitorSettings, ABadValueNamesFileFieldAndValue) {
  const std::string file = ConfigPath();
  EXPECT_EQ(Refusal("ts_s: 0.001\ndelay_window_s: -1\n"),
            file + ": field \"delay_window_s\": value -1 is not a positive number of seconds");
  EXPECT_EQ(Refusal("ts_s: 0.001\nreport_period_s: -2\n"),
            file + ": field \"report_period_s\": value -2 is not a non-negative number of seconds");
  EXPECT_EQ(Refusal("ts_s: -0.001\n"),
            file + ": field \"ts_s\": value -0.001 is not a positive number of seconds");
  EXPECT_EQ(Refusal("ts_s: 0.001\nname: \"a-monitor-name-longer-than-31-bytes\"\n"),
            file + ": field \"name\": value \"a-monitor-name-longer-than-31-bytes\" is longer than 31 bytes");
  EXPECT_EQ(Refusal("ts_s: 0.001\nlatency_exact_samples: 0\n"),
            file + ": field \"latency_exact_samples\": value 0 must be at least 1");
}

TEST(LoadMonitorSettings, RangesThatContradictEachOtherAreRefused) {
  const std::string file = ConfigPath();
  const std::string range = Refusal("ts_s: 0.001\ndelay_search_min_s: 0.2\ndelay_search_max_s: 0.1\n");
  EXPECT_EQ(range.rfind(file + ": field \"delay_search_max_s\": value 0.1 is not above delay_search_min_s", 0), 0u)
      << range;
  // The delay window must hold at least 20 samples.
  const std::string window = Refusal("ts_s: 0.1\ndelay_window_s: 1\n");
  EXPECT_EQ(window.rfind(file + ": field \"delay_window_s\": value 1 is shorter than 20 sampling periods", 0), 0u)
      << window;
}

TEST(LoadMonitorSettings, AMissingSamplingPeriodAndAnUnknownFieldAreRefused) {
  const std::string file = ConfigPath();
  EXPECT_EQ(Refusal("name: \"m\"\n"),
            file + ": field \"ts_s\": is required (the plant's sampling period in seconds)");
  const std::string unknown = Refusal("ts_s: 0.001\ndelay_windows: 2\n");
  EXPECT_EQ(unknown.rfind(file + ":2:", 0), 0u) << unknown;
  EXPECT_NE(unknown.find("\"delay_windows\""), std::string::npos) << unknown;
}

TEST(LoadMonitorSettings, AMissingFileIsNamed) {
  const std::string path = "/nonexistent/monitor.textproto";
  try {
    LoadMonitorSettings(path);
    FAIL() << "no exception";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read: no such file");
  }
}

TEST(LoadMonitorSettings, TheDashboardIsOffUnlessAPortIsGiven) {
  MonitorSettings s = LoadMonitorSettings(WriteConfig("ts_s: 0.01\n"));
  EXPECT_EQ(s.dashboard_port, 0);
  EXPECT_EQ(s.dashboard_address, "127.0.0.1");
  s = LoadMonitorSettings(WriteConfig("ts_s: 0.01\ndashboard_port: 8080\ndashboard_window_s: 5\n"));
  EXPECT_EQ(s.dashboard_port, 8080);
  EXPECT_DOUBLE_EQ(s.dashboard_window_s, 5.0);
  const std::string bad = Refusal("ts_s: 0.01\ndashboard_port: 70000\n");
  EXPECT_NE(bad.find("dashboard_port"), std::string::npos) << bad;
  EXPECT_NE(bad.find("70000"), std::string::npos) << bad;
  EXPECT_NE(Refusal("ts_s: 0.01\ndashboard_window_s: 0\n").find("dashboard_window_s"), std::string::npos);
}

}  // namespace
}  // namespace derivlab::monitor
