add_library(derivlab_plot STATIC src/plot.cpp)
target_include_directories(derivlab_plot PUBLIC include)
add_library(derivlab::plot ALIAS derivlab_plot)
