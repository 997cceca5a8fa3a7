# `derivlab lab ...`: the process launcher for lab deployments and the estimator-control client.
add_library(derivlab_launch STATIC src/launcher.cpp src/child.cpp src/variant_control.cpp)
target_include_directories(derivlab_launch PUBLIC include)
target_link_libraries(derivlab_launch PUBLIC derivlab::config derivlab::config_proto
                      derivlab::dds derivlab::msg)
add_library(derivlab::launch ALIAS derivlab_launch)
