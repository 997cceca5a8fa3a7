# derivlab::lab: the lab and the scenario as a library. `derivlab lab up` (launcher.h) and the
# estimator-control client (variant_control.h); the step joiner the services share; the
# distributed pendulum scenario (service configs built as their protobuf messages, the
# processes started and supervised, their results heard on DDS, scored like the in-process
# simulation); the scenario's report and figures.
add_library(derivlab_lab STATIC
  src/launcher.cpp src/variant_control.cpp
  src/step_joiner.cpp src/event_watch.cpp src/lab_status.cpp
  src/scenario.cpp src/scenario_configs.cpp src/scenario_listener.cpp src/scenario_result.cpp
  src/scenario_services.cpp
  src/scenario_report.cpp)
target_include_directories(derivlab_lab PUBLIC include)
# LoadDeployment throws config::ConfigError, so derivlab::config is public; EventWatch holds a
# DDS reader of the LabEvent type (derivlab::dds, derivlab::msg).
target_link_libraries(derivlab_lab
  PUBLIC derivlab::pendulum derivlab::process derivlab::config derivlab::config_proto
         nlohmann_json::nlohmann_json derivlab::dds derivlab::msg derivlab::monitor
  PRIVATE derivlab::estimator derivlab::plot derivlab::text derivlab::service derivlab::version)
add_library(derivlab::lab ALIAS derivlab_lab)
