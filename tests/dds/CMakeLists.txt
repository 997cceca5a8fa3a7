# The RAII DDS layer against real Cyclone DDS on loopback, in one process.
derivlab_gtest(derivlab_dds_test SOURCES dds_test.cpp LIBS derivlab::dds derivlab::msg
               LABELS dds TIMEOUT 60)
