# derivlab/msg: names, states, topic traits and channel helpers (no DDS traffic).
derivlab_gtest(derivlab_msg_test SOURCES topics_test.cpp channels_test.cpp LIBS derivlab::msg
               LABELS msg unit TIMEOUT 60)
