# The service skeleton (common/service) in one process, on its own loopback DDS domain.
derivlab_gtest(derivlab_service_test SOURCES service_test.cpp event_writer_test.cpp peer_watch_test.cpp
                                      plant_watch_test.cpp timing_writer_test.cpp
               LIBS derivlab::service LABELS unit TIMEOUT 60)
# EndReason: the exit codes (no DDS).
derivlab_gtest(derivlab_end_reason_test SOURCES end_reason_test.cpp LIBS derivlab::service LABELS unit)
# InputClock: the start-up and silence timeouts (no DDS).
derivlab_gtest(derivlab_input_clock_test SOURCES input_clock_test.cpp LIBS derivlab::service LABELS unit)
# The log level from --log-level or $DERIVLAB_LOG_LEVEL, a misspelt one refused (no DDS).
derivlab_gtest(derivlab_log_level_test SOURCES log_level_test.cpp LIBS derivlab::service LABELS unit)
# The same refusal from a real service binary: exit code 2 and the message, for the flag and
# for the variable (the loopback profile is set anyway: the service must not get that far).
foreach(source IN ITEMS flag variable)
  add_test(NAME derivlab_service_bad_log_level_${source}
           COMMAND ${CMAKE_COMMAND} -DSERVICE=$<TARGET_FILE:derivlab-estimator> -DSOURCE=${source}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/bad_log_level_test.cmake)
  set_tests_properties(derivlab_service_bad_log_level_${source} PROPERTIES LABELS unit TIMEOUT 30
                       ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI}")
endforeach()
# The /metrics endpoint: config and environment, a plain HTTP GET of it (no DDS).
derivlab_gtest(derivlab_metrics_test SOURCES metrics_test.cpp LIBS derivlab::service LABELS unit)
