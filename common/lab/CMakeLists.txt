# derivlab::lab: the lab and the scenario as a library: the step joiner the services share,
# and the scenario's report and figures.
add_library(derivlab_lab STATIC
  src/step_joiner.cpp
  src/scenario_report.cpp)
target_include_directories(derivlab_lab PUBLIC include ${PROJECT_SOURCE_DIR}/services/cli)
target_link_libraries(derivlab_lab PUBLIC derivlab::pendulum nlohmann_json::nlohmann_json
                      PRIVATE derivlab::plot)
add_library(derivlab::lab ALIAS derivlab_lab)
