# derivlab-monitor: thin DDS adapter over derivlab::monitor. The settings loader is a plain
# library (no DDS) so its validation can be tested alone.
add_library(derivlab_monitor_settings STATIC monitor_settings.cpp)
target_include_directories(derivlab_monitor_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab_monitor_settings PUBLIC derivlab::monitor derivlab::config
                      derivlab::config_proto)

add_executable(derivlab-monitor main.cpp monitor_node.cpp)
target_link_libraries(derivlab-monitor PRIVATE derivlab_monitor_settings derivlab::service)
