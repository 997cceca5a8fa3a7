# derivlab-plant's plain library: models, sensor, pacing (no DDS); one file per header of
# common/plant.
derivlab_gtest(derivlab_plant_test
               SOURCES chen_plant_test.cpp pacer_test.cpp pendulum_plant_test.cpp plant_model_test.cpp
                       recorded_plant_test.cpp sensor_test.cpp
               LIBS derivlab::plant derivlab::config derivlab::config_proto derivlab::analysis
                    derivlab::estimator
               LABELS plant TIMEOUT 60)
# derivlab-plant as a real process in closed loop with a test-side controller (DDS domains
# 86-89 and 92-93, one per test so that they may run in parallel).
derivlab_gtest(derivlab_plant_node_test SOURCES plant_node_test.cpp LIBS derivlab::dds derivlab::msg derivlab::process
               LABELS plant integration TIMEOUT 120)
# A stand-in controller process (answers every measurement) that plant_node_test kills.
add_executable(derivlab_test_echo_controller echo_controller.cpp)
target_link_libraries(derivlab_test_echo_controller PRIVATE derivlab::dds derivlab::msg)
add_dependencies(derivlab_plant_node_test derivlab-plant derivlab_test_echo_controller)
# The recorded plant on a derivlab MCAP recording written in the test (no DDS).
if(TARGET derivlab_mcap)
  derivlab_gtest(derivlab_recorded_mcap_test SOURCES recorded_mcap_test.cpp
                 LIBS derivlab::plant derivlab::config derivlab::config_proto derivlab::analysis
                      derivlab::estimator derivlab::mcap
                 LABELS plant mcap TIMEOUT 60)
endif()
