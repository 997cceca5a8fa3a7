# The RAII DDS layer against real Cyclone DDS on loopback, in one process; one file per header of
# common/dds.
derivlab_gtest(derivlab_dds_test
               SOURCES entity_test.cpp qos_test.cpp status_test.cpp topic_test.cpp waitset_test.cpp
               LIBS derivlab::dds derivlab::msg
               LABELS dds TIMEOUT 60)
