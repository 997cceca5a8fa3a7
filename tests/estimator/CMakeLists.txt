derivlab_gtest(derivlab_estimator_tests
  SOURCES design_test.cpp design_error_test.cpp refusal_test.cpp streaming_test.cpp
          uniform_filter_test.cpp shared_window_test.cpp
          variant_bank_test.cpp
  LIBS derivlab::estimator
  LABELS unit)
derivlab_gtest(derivlab_differentiator_tests
  SOURCES differentiator_spec_test.cpp least_squares_differentiator_test.cpp jacobi_test.cpp
          butterworth_test.cpp kalman_test.cpp levant_test.cpp theory_test.cpp
          differentiator_test.cpp
  LIBS derivlab::estimator
  LABELS unit)
