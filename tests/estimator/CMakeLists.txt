derivlab_gtest(derivlab_estimator_tests
  SOURCES design_test.cpp design_error_test.cpp refusal_test.cpp streaming_test.cpp
          variant_bank_test.cpp kalman_test.cpp levant_test.cpp
  LIBS derivlab::estimator
  LABELS unit)
