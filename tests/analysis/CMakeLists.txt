derivlab_gtest(derivlab_analysis_test
  SOURCES delay_test.cpp csv_test.cpp montecarlo_test.cpp chen_study_test.cpp estimate_signal_test.cpp
    design_assistant_test.cpp tune_test.cpp compare_test.cpp
  LIBS derivlab::analysis derivlab::chen
  LABELS analysis)
