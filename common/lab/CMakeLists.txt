# The pendulum lab's distributed scenario: the service configs built as their protobuf
# messages, the service processes started and supervised, their results heard on DDS and
# scored like the in-process simulation.
add_library(derivlab_lab STATIC
  src/scenario.cpp src/scenario_configs.cpp src/scenario_listener.cpp src/scenario_result.cpp
  src/scenario_services.cpp)
target_include_directories(derivlab_lab PUBLIC include)
target_link_libraries(derivlab_lab
  PUBLIC derivlab::pendulum derivlab::config_proto
  PRIVATE derivlab::launch derivlab::dds derivlab::msg nlohmann_json::nlohmann_json)
add_library(derivlab::lab ALIAS derivlab_lab)
