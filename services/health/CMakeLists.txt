# derivlab-health: the containers' healthcheck (reads a service's ServiceHealth on DDS).
add_executable(derivlab-health main.cpp health_check.cpp)
target_include_directories(derivlab-health PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-health PRIVATE derivlab::msg derivlab::msg_validate derivlab::dds CLI11::CLI11 fmt::fmt
                      derivlab::version)
