# Helpers on the lab's message types (no DDS traffic).
derivlab_gtest(derivlab_msg_channels_test SOURCES channels_test.cpp LIBS derivlab::msg LABELS lab TIMEOUT 60)
