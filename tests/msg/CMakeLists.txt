# derivlab/msg/topics.h: names, states and topic traits (no participant needed).
derivlab_gtest(derivlab_msg_test SOURCES topics_test.cpp LIBS derivlab::msg LABELS msg)
