# The lab backbone: unit tests of its plain libraries, and multi-process integration tests
# with real derivlab-plant / derivlab-estimator / derivlab processes on loopback DDS
# (domains 10-39, one per test so they may run in parallel).
add_library(derivlab_lab_harness STATIC lab_harness.cpp)
target_link_libraries(derivlab_lab_harness PUBLIC derivlab::dds derivlab::msg)
target_compile_definitions(derivlab_lab_harness PRIVATE
  DERIVLAB_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" DERIVLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

derivlab_gtest(derivlab_variant_control_test SOURCES variant_control_test.cpp
               LIBS derivlab::lab derivlab::estimator LABELS lab TIMEOUT 60)
# derivlab-estimator's judgement of control requests (its source compiled here; no DDS).
derivlab_gtest(derivlab_control_request_test SOURCES control_request_test.cpp
               ${PROJECT_SOURCE_DIR}/services/estimator/control_request.cpp
               LIBS derivlab::estimator derivlab::msg LABELS lab unit TIMEOUT 60)
target_include_directories(derivlab_control_request_test PRIVATE ${PROJECT_SOURCE_DIR}/services/estimator)
derivlab_gtest(derivlab_lab_test SOURCES lab_test.cpp bad_input_test.cpp launcher_test.cpp
               LIBS derivlab_lab_harness derivlab::config derivlab::lab
               LABELS lab integration TIMEOUT 90)
# The integration tests run the real executables.
add_dependencies(derivlab_lab_test derivlab derivlab-plant derivlab-estimator)
derivlab_gtest(derivlab_step_joiner_test SOURCES step_joiner_test.cpp LIBS derivlab::lab LABELS lab TIMEOUT 60)
# The scenario report from synthetic runs (no DDS, no processes).
derivlab_gtest(derivlab_scenario_report_test SOURCES scenario_report_test.cpp
               LIBS derivlab::lab LABELS lab)
# The distributed pendulum scenario's service configs (no DDS).
derivlab_gtest(lab_scenario_configs_test SOURCES scenario_configs_test.cpp LIBS derivlab::lab LABELS lab pendulum)
# lab::RunDistributedScenario as a library: the real service processes on domain 79.
derivlab_gtest(derivlab_lab_scenario_test SOURCES scenario_test.cpp LIBS derivlab::lab
               LABELS lab pendulum multiprocess TIMEOUT 600)
add_dependencies(derivlab_lab_scenario_test derivlab-plant derivlab-estimator derivlab-diagnosis
                 derivlab-controller derivlab-monitor)
# lab::EventWatch and `derivlab lab events`: LabEvents heard on DDS domain 41.
derivlab_gtest(derivlab_lab_event_watch_test SOURCES event_watch_test.cpp LIBS derivlab::lab
               LABELS lab cli TIMEOUT 300)
target_compile_definitions(derivlab_lab_event_watch_test PRIVATE DERIVLAB_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(derivlab_lab_event_watch_test derivlab)
# Bad DDS samples of every reason reach each running service (domains 21-25), and a refused
# add-variant on a live Chen lab.
derivlab_gtest(derivlab_lab_bad_samples_test SOURCES bad_samples_test.cpp
               LIBS derivlab_lab_harness nlohmann_json::nlohmann_json
               LABELS lab integration multiprocess TIMEOUT 120)
add_dependencies(derivlab_lab_bad_samples_test derivlab derivlab-plant derivlab-estimator derivlab-monitor
                 derivlab-diagnosis derivlab-controller)
target_compile_definitions(derivlab_lab_bad_samples_test PRIVATE DERIVLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# A recorded CSV log played by derivlab-plant into derivlab-estimator: the estimates and the
# offline reference match analysis::EstimateSignal on the same CSV (domain 37).
derivlab_gtest(derivlab_recorded_lab_test SOURCES recorded_lab_test.cpp
               LIBS derivlab_lab_harness derivlab::analysis LABELS lab integration multiprocess TIMEOUT 300)
add_dependencies(derivlab_recorded_lab_test derivlab-plant derivlab-estimator)
# The recorded plant on a recording of a real Chen run and on a CSV without truth, scored by
# derivlab-monitor (the recording's truth; the reference the plant announces), and bad
# recordings (domains 143-145).
if(TARGET derivlab_mcap AND TARGET derivlab-recorder)
  derivlab_gtest(derivlab_recorded_source_test SOURCES recorded_source_test.cpp
                 LIBS derivlab_lab_harness derivlab::mcap nlohmann_json::nlohmann_json
                 LABELS lab integration multiprocess TIMEOUT 600)
  add_dependencies(derivlab_recorded_source_test derivlab derivlab-recorder derivlab-plant derivlab-estimator
                   derivlab-monitor)
  target_compile_definitions(derivlab_recorded_source_test PRIVATE DERIVLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# `lab up --metrics` and `lab status` on a short Chen A/B lab (domains 84 and 188): every service's
# /metrics scraped and parsed, its counters checked against report.json and `lab status --json`.
add_test(NAME derivlab_lab_metrics
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/metrics_lab_test.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR})
set_tests_properties(derivlab_lab_metrics PROPERTIES ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}"
                     TIMEOUT 300 LABELS "lab;integration;multiprocess;metrics")
# A CSV log with epoch timestamps, jitter and clock drift through plant, estimator and monitor:
# every good sample accepted at its own time, the estimates those of `derivlab estimate` on the
# same CSV (domain 170).
derivlab_gtest(derivlab_recorded_clock_test SOURCES recorded_clock_test.cpp
               LIBS derivlab_lab_harness derivlab::analysis nlohmann_json::nlohmann_json
               LABELS lab integration multiprocess TIMEOUT 300)
add_dependencies(derivlab_recorded_clock_test derivlab derivlab-plant derivlab-estimator derivlab-monitor)
