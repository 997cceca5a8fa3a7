# derivlab::lab: plain building blocks of the lab's services (no DDS in here).
add_library(derivlab_lab STATIC
  src/step_joiner.cpp)
target_include_directories(derivlab_lab PUBLIC include)
add_library(derivlab::lab ALIAS derivlab_lab)
