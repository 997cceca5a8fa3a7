# derivlab::monitor: the live A/B comparison's science (alignment, delay and noise measurement,
# latency percentiles, report writing). Plain C++: no DDS in here; services/monitor adapts it.
add_library(derivlab_monitor STATIC
  src/latency_stats.cpp
  src/timing_figures.cpp
  src/alignment.cpp
  src/truth_store.cpp
  src/variant_tracker.cpp
  src/monitor.cpp
  src/report.cpp)
target_include_directories(derivlab_monitor PUBLIC include)
target_link_libraries(derivlab_monitor PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json derivlab::estimator
                      PRIVATE derivlab::plot derivlab::version)
add_library(derivlab::monitor ALIAS derivlab_monitor)

# The monitor service's settings from its protobuf config, validated (no DDS).
add_library(derivlab_monitor_settings STATIC src/settings.cpp)
target_include_directories(derivlab_monitor_settings PUBLIC include)
target_link_libraries(derivlab_monitor_settings PUBLIC derivlab::monitor derivlab::config
                      derivlab::config_proto)
add_library(derivlab::monitor_settings ALIAS derivlab_monitor_settings)
