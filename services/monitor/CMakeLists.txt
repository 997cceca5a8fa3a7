# derivlab-monitor: a thin DDS adapter over derivlab::monitor.
add_executable(derivlab-monitor main.cpp monitor_node.cpp)
target_include_directories(derivlab-monitor PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(derivlab-monitor PRIVATE derivlab::monitor_settings derivlab::service)
# The live dashboard (derivlab::dashboard) and its page's files, found beside bin/.
target_link_libraries(derivlab-monitor PRIVATE derivlab::dashboard derivlab::lab derivlab::process)
add_dependencies(derivlab-monitor derivlab_dashboard_www)
