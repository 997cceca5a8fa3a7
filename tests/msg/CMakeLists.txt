# derivlab/msg: names, states, topic traits and channel helpers (no DDS traffic).
derivlab_gtest(derivlab_msg_test SOURCES topics_test.cpp channels_test.cpp estimate_batch_test.cpp LIBS derivlab::msg
               LABELS msg unit TIMEOUT 60)
# derivlab/msg/validate.h: every reason of every message type's check.
derivlab_gtest(derivlab_msg_validate_test SOURCES validate_test.cpp LIBS derivlab::msg_validate
               LABELS msg unit TIMEOUT 60)
