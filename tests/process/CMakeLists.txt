# common/process: child processes (plain shell children, no DDS) and the shared environment.
derivlab_gtest(process_child_test SOURCES child_test.cpp LIBS derivlab::process LABELS process)
derivlab_gtest(process_environment_test SOURCES environment_test.cpp LIBS derivlab::process LABELS process)
derivlab_gtest(process_spec_test SOURCES spec_test.cpp LIBS derivlab::process LABELS process)
