# Simulated plants (the PlantModel interface, Chen's oscillator, the inverted pendulum with its
# faults), the sensor model and the pacers. Plain C++: no DDS; the plant service wires them up.
add_library(derivlab_plant STATIC src/chen_plant.cpp src/plant_models.cpp src/pacer.cpp
            src/pendulum_plant.cpp src/recorded_plant.cpp)
target_include_directories(derivlab_plant PUBLIC include)
target_link_libraries(derivlab_plant PUBLIC derivlab::chen derivlab::config
                      derivlab::config_proto derivlab::pendulum
                      PRIVATE derivlab::analysis)
add_library(derivlab::plant ALIAS derivlab_plant)
# A derivlab MCAP recording as the recorded plant's log (needs derivlab::mcap, i.e. zstd).
if(TARGET derivlab_mcap)
  target_sources(derivlab_plant PRIVATE src/recorded_mcap.cpp)
  target_link_libraries(derivlab_plant PRIVATE derivlab::mcap)
  target_compile_definitions(derivlab_plant PRIVATE DERIVLAB_HAVE_MCAP=1)
endif()
