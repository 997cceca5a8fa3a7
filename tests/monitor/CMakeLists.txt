# Unit tests of derivlab::monitor (no DDS) and the multi-process monitor tests (DDS domains 40-59).
derivlab_gtest(derivlab_monitor_test
  SOURCES latency_stats_test.cpp timing_figures_test.cpp alignment_test.cpp variant_tracker_test.cpp report_test.cpp
          monitor_test.cpp truth_store_test.cpp settings_test.cpp
  LIBS derivlab::monitor derivlab::monitor_settings derivlab::config derivlab::plot
       nlohmann_json::nlohmann_json derivlab::version
  LABELS monitor unit)

# Real processes on loopback DDS (and a derivlab/variant_summary reader in the test); each test
# uses its own domain (40-59). SERIAL: four 1 kHz processes per test are enough load for this
# 2-core machine.
derivlab_gtest(derivlab_monitor_lab_test
  SOURCES monitor_lab_test.cpp
  LIBS nlohmann_json::nlohmann_json derivlab::dds derivlab::msg derivlab::version
  LABELS monitor lab multiprocess
  TIMEOUT 240
  SERIAL)
add_dependencies(derivlab_monitor_lab_test derivlab-monitor derivlab-plant derivlab-estimator derivlab)

# The monitor's memory over a long synthetic run (no DDS; a few seconds).
derivlab_gtest(derivlab_monitor_memory_test
  SOURCES memory_test.cpp
  LIBS derivlab::monitor
  LABELS monitor unit)

# A BATCH-publishing estimator with 256 variants, a plant as fast as possible and the monitor
# (DDS domain 190): every variant complete and in order at the monitor.
derivlab_gtest(derivlab_monitor_batch_lab_test
  SOURCES batch_lab_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS monitor lab multiprocess
  TIMEOUT 300
  SERIAL)
add_dependencies(derivlab_monitor_batch_lab_test derivlab-monitor derivlab-plant derivlab-estimator)
