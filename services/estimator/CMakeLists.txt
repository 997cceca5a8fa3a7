# derivlab-estimator: a thin DDS adapter around derivlab::estimator's variant bank.
add_executable(derivlab-estimator main.cpp estimator_node.cpp control_request.cpp)
target_include_directories(derivlab-estimator PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-estimator PRIVATE derivlab::estimator derivlab::service
                      derivlab::config_proto)
