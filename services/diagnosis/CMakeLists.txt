# derivlab-diagnosis: a thin DDS adapter around derivlab::pendulum::SideStepDiagnosis.
add_executable(derivlab-diagnosis main.cpp diagnosis_node.cpp)
target_include_directories(derivlab-diagnosis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-diagnosis PRIVATE derivlab::lab derivlab::msg derivlab::pendulum derivlab::service
                      derivlab::config derivlab::config_proto)
