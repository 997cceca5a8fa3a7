# Runs the real `derivlab` binary, so it must be built first.
derivlab_gtest(derivlab_cli_test SOURCES cli_test.cpp LIBS nlohmann_json::nlohmann_json
               LABELS cli TIMEOUT 300)
add_dependencies(derivlab_cli_test derivlab)
