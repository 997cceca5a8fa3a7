# derivlab/text/number.h: the numbers in messages.
derivlab_gtest(derivlab_text_test SOURCES number_test.cpp LIBS derivlab::text LABELS text)
