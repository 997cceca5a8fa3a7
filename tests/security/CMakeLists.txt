# DDS Security: `derivlab security init` makes documents openssl verifies; a Chen A/B lab runs
# with `lab up --security`; a participant without credentials receives nothing and changes
# nothing; a read-only identity cannot write estimator control or commands; an expired or
# unsigned permissions file stops a service at start, naming the file; the monitor's identity
# cannot write estimator control, but its dashboard's requests go through as the operator.
# Real processes on loopback DDS, domains 201, 202, 203, 115 and 116.
if(NOT TARGET derivlab-recorder)
  return()
endif()
derivlab_gtest(derivlab_security_test SOURCES security_test.cpp
               LIBS derivlab_lab_harness derivlab::security derivlab::mcap derivlab::dashboard
                    nlohmann_json::nlohmann_json
               LABELS security lab multiprocess TIMEOUT 400)
target_include_directories(derivlab_security_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/lab)
add_dependencies(derivlab_security_test derivlab derivlab-recorder derivlab-plant
                 derivlab-estimator derivlab-monitor)
