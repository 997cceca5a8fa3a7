# The lab's run-level libraries: what `derivlab scenario` and the tests share (the scenario's
# report and figures). Plain C++ over the pendulum and plot libraries.
add_library(derivlab_lab STATIC src/scenario_report.cpp)
target_include_directories(derivlab_lab PUBLIC include ${PROJECT_SOURCE_DIR}/services/cli)
target_link_libraries(derivlab_lab PUBLIC derivlab::pendulum nlohmann_json::nlohmann_json PRIVATE derivlab::plot)
add_library(derivlab::lab ALIAS derivlab_lab)
