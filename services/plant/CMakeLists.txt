# derivlab-plant: a thin DDS adapter around derivlab::plant (models, sensors, pacers).
add_executable(derivlab-plant main.cpp plant_node.cpp)
target_include_directories(derivlab-plant PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-plant PRIVATE derivlab::plant derivlab::service)
