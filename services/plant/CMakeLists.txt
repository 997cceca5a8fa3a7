# derivlab-plant. The models, the sensor and the pacers are a plain library (no DDS) so they can
# be tested alone; the node and main wire them to DDS.
add_library(derivlab_plant_models STATIC chen_plant.cpp plant_models.cpp pacer.cpp
            pendulum_plant.cpp)  # pendulum_plant: the pendulum engineer's model
target_include_directories(derivlab_plant_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab_plant_models PUBLIC derivlab::chen derivlab::config
                      derivlab::config_proto derivlab::pendulum)

add_executable(derivlab-plant main.cpp plant_node.cpp)
target_link_libraries(derivlab-plant PRIVATE derivlab_plant_models derivlab::service)
