# Reusable analysis helpers of the command-line tool: delay measurement by alignment, CSV column
# reading with line-numbered errors, and the Monte Carlo noise-gain check. Plain C++, no DDS.
add_library(derivlab_analysis STATIC src/delay.cpp src/csv.cpp src/montecarlo.cpp)
target_include_directories(derivlab_analysis PUBLIC include)
target_link_libraries(derivlab_analysis PUBLIC derivlab::estimator)
add_library(derivlab::analysis ALIAS derivlab_analysis)
