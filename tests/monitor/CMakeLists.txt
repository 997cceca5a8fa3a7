# Unit tests of derivlab::monitor (no DDS) and the multi-process monitor tests (DDS domains 40-59).
derivlab_gtest(derivlab_monitor_test
  SOURCES latency_stats_test.cpp alignment_test.cpp variant_tracker_test.cpp report_test.cpp
  LIBS derivlab::monitor derivlab::plot nlohmann_json::nlohmann_json
  LABELS monitor unit)
