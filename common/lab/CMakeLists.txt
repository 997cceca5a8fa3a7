# The distributed lab as a whole: `derivlab lab up` (launcher.h) and the estimator-control
# client (variant_control.h).
add_library(derivlab_lab STATIC src/launcher.cpp src/variant_control.cpp)
target_include_directories(derivlab_lab PUBLIC include)
# LoadDeployment throws config::ConfigError, so derivlab::config is public.
target_link_libraries(derivlab_lab PUBLIC derivlab::process derivlab::config
                      PRIVATE derivlab::config_proto derivlab::dds derivlab::msg derivlab::estimator)
add_library(derivlab::lab ALIAS derivlab_lab)
