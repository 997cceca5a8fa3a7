# derivlab-recorder: a Chen A/B lab recorded with `derivlab lab up --record` and read back with
# derivlab::mcap; a recorder started late still gets the transient-local topics; a recorder
# killed with SIGKILL leaves its flushed chunks readable; a write error ends it with exit 1.
# Real processes on loopback DDS, domains 61 and 62.
if(NOT TARGET derivlab-recorder)
  return()
endif()
derivlab_gtest(derivlab_recorder_test SOURCES recorder_test.cpp
               LIBS derivlab_lab_harness derivlab::mcap nlohmann_json::nlohmann_json
               LABELS recorder lab multiprocess TIMEOUT 300)
target_include_directories(derivlab_recorder_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/lab)
add_dependencies(derivlab_recorder_test derivlab derivlab-recorder derivlab-plant
                 derivlab-estimator derivlab-monitor)
