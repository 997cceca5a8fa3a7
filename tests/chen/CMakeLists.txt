derivlab_gtest(derivlab_chen_test SOURCES chen_test.cpp LIBS derivlab::chen LABELS chen)
