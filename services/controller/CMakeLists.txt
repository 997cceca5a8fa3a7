# derivlab-controller: a thin DDS adapter around derivlab::pendulum::PendulumController.
add_executable(derivlab-controller main.cpp controller_node.cpp)
target_include_directories(derivlab-controller PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-controller PRIVATE derivlab::lab derivlab::msg derivlab::pendulum derivlab::service
                      derivlab::config derivlab::config_proto)
