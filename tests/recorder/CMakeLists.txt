# derivlab-recorder: a Chen A/B lab recorded with `derivlab lab up --record` and read back with
# derivlab::mcap; a recorder started late still gets the transient-local topics; a recorder
# killed with SIGKILL leaves its flushed chunks readable; a write error ends it with exit 1;
# `derivlab scenario --record` records the pendulum run from its first step.
# A recorder with keep_existing adds run-2.mcap beside an existing run.mcap.
# Real processes on loopback DDS, domains 110-113 and 186 (114: the reference reader check;
# 61-64 belong to the diagnosis and controller service tests).
if(NOT TARGET derivlab-recorder)
  return()
endif()
derivlab_gtest(derivlab_recorder_test SOURCES recorder_test.cpp
               LIBS derivlab_lab_harness derivlab::mcap nlohmann_json::nlohmann_json
               LABELS recorder lab multiprocess TIMEOUT 300)
target_include_directories(derivlab_recorder_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/lab)
add_dependencies(derivlab_recorder_test derivlab derivlab-recorder derivlab-plant
                 derivlab-estimator derivlab-monitor derivlab-diagnosis derivlab-controller)

# The format's reference TypeScript reader decodes a real recording with its embedded IDL
# (the packages tests/mcap/node pins, installed by npm ci into this build folder).
add_test(NAME derivlab_recorder_reference_reader
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_recording_check.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/node
                 ${CMAKE_CURRENT_BINARY_DIR}/reference)
set_tests_properties(derivlab_recorder_reference_reader PROPERTIES
                     LABELS "node;recorder;multiprocess" TIMEOUT 300
                     ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}")
