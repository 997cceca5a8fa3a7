# The service skeleton (common/service) in one process, on its own loopback DDS domain.
derivlab_gtest(derivlab_service_test SOURCES service_test.cpp event_writer_test.cpp peer_watch_test.cpp
                                      plant_watch_test.cpp timing_writer_test.cpp
               LIBS derivlab::service LABELS unit TIMEOUT 60)
# EndReason: the exit codes (no DDS).
derivlab_gtest(derivlab_end_reason_test SOURCES end_reason_test.cpp LIBS derivlab::service LABELS unit)
# InputClock: the start-up and silence timeouts (no DDS).
derivlab_gtest(derivlab_input_clock_test SOURCES input_clock_test.cpp LIBS derivlab::service LABELS unit)
