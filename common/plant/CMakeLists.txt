# Simulated plants (the PlantModel interface, Chen's oscillator, the inverted pendulum with its
# faults), the sensor model and the pacers. Plain C++: no DDS; the plant service wires them up.
add_library(derivlab_plant STATIC src/chen_plant.cpp src/plant_models.cpp src/pacer.cpp
            src/pendulum_plant.cpp src/recorded_plant.cpp)
target_include_directories(derivlab_plant PUBLIC include)
target_link_libraries(derivlab_plant PUBLIC derivlab::chen derivlab::config
                      derivlab::config_proto derivlab::pendulum
                      PRIVATE derivlab::analysis)
add_library(derivlab::plant ALIAS derivlab_plant)
