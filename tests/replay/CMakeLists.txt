# `derivlab replay`: a recorded Chen A/B run replayed into estimators of the same configs gives
# the recorded estimates bit for bit; damaged files, bad samples, bad flags. Real processes on
# loopback DDS, domains 183-185 and 187.
if(NOT TARGET derivlab_replay OR NOT TARGET derivlab-recorder)
  return()
endif()
derivlab_gtest(derivlab_replay_test SOURCES replay_test.cpp
               LIBS derivlab_lab_harness derivlab::mcap derivlab::config derivlab::config_proto
               LABELS replay lab multiprocess TIMEOUT 400)
target_include_directories(derivlab_replay_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/lab)
add_dependencies(derivlab_replay_test derivlab derivlab-recorder derivlab-plant
                 derivlab-estimator derivlab-monitor)
