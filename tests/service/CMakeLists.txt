# The service skeleton (common/service) in one process, on its own loopback DDS domain.
derivlab_gtest(derivlab_service_test SOURCES service_test.cpp event_writer_test.cpp timing_writer_test.cpp LIBS derivlab::service
               LABELS unit TIMEOUT 60)
