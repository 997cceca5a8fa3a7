# derivlab-monitor: a thin DDS adapter over derivlab::monitor.
add_executable(derivlab-monitor main.cpp monitor_node.cpp)
target_include_directories(derivlab-monitor PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-monitor PRIVATE derivlab::monitor_settings derivlab::service)
