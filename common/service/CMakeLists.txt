# The skeleton every derivlab service shares: flags, logger, signals -> guard condition, health.
add_library(derivlab_service STATIC src/service.cpp src/event_writer.cpp src/end_reason.cpp
            src/peer_watch.cpp src/plant_watch.cpp src/timing_writer.cpp src/metrics.cpp)
target_include_directories(derivlab_service PUBLIC include)
target_link_libraries(derivlab_service PUBLIC derivlab::dds derivlab::msg derivlab::msg_validate derivlab::config
                      derivlab::monitor spdlog::spdlog CLI11::CLI11 Threads::Threads
                      prometheus-cpp::core prometheus-cpp::pull derivlab::config_proto
                      PRIVATE derivlab::process derivlab::version)
add_library(derivlab::service ALIAS derivlab_service)
