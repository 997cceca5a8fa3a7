# Reusable analysis helpers of the command-line tool: delay measurement by alignment, CSV column
# reading with line-numbered errors, the Monte Carlo noise-gain check and the delay study of
# Chen's oscillator (Fig. 1/2), the derivatives of a recorded signal, the design assistant of
# Section IV, the tuner of the differentiator families and their causal benchmark (tune.h,
# compare.h). Plain C++, no DDS.
add_library(derivlab_analysis STATIC src/delay.cpp src/csv.cpp src/montecarlo.cpp src/chen_study.cpp
  src/design_assistant.cpp src/estimate_signal.cpp src/tune.cpp src/compare.cpp)
target_include_directories(derivlab_analysis PUBLIC include)
target_link_libraries(derivlab_analysis PUBLIC derivlab::estimator derivlab::chen PRIVATE derivlab::plot derivlab::pendulum derivlab::text)
add_library(derivlab::analysis ALIAS derivlab_analysis)
