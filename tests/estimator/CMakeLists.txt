derivlab_gtest(derivlab_estimator_tests
  SOURCES design_test.cpp streaming_test.cpp
  LIBS derivlab::estimator
  LABELS unit)
