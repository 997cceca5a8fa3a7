# The libFuzzer harnesses, built only in the sanitized second tree (see CMakeLists.txt). Each is
# one executable fuzz_<name>; `fuzz_<name> -help=1` lists libFuzzer's options.
function(derivlab_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFINES;INCLUDES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_definitions(${name} PRIVATE ${F_DEFINES}
                             DERIVLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${F_INCLUDES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

# The config loaders of the services (their node sources, compiled here: the loaders open no
# DDS entity) and of the monitor and `derivlab lab up`. Of derivlab::lab only the two sources
# they use are compiled (the library's scenario code is most of its build time).
set(services ${PROJECT_SOURCE_DIR}/services)
set(lab ${PROJECT_SOURCE_DIR}/common/lab)
add_library(fuzz_lab_parts STATIC ${lab}/src/step_joiner.cpp ${lab}/src/launcher.cpp)
target_include_directories(fuzz_lab_parts PUBLIC ${lab}/include)
target_link_libraries(fuzz_lab_parts PUBLIC derivlab::process derivlab::config derivlab::config_proto
                      derivlab::msg PRIVATE derivlab::text derivlab::service)
derivlab_fuzzer(fuzz_config_estimator SOURCES config_fuzz.cpp ${services}/estimator/estimator_node.cpp
  ${services}/estimator/control_request.cpp
  LIBS derivlab::estimator derivlab::service derivlab::config_proto
  DEFINES DERIVLAB_FUZZ_ESTIMATOR INCLUDES ${services}/estimator)
derivlab_fuzzer(fuzz_config_plant SOURCES config_fuzz.cpp ${services}/plant/plant_node.cpp
  LIBS derivlab::plant derivlab::service DEFINES DERIVLAB_FUZZ_PLANT INCLUDES ${services}/plant)
derivlab_fuzzer(fuzz_config_recorder SOURCES config_fuzz.cpp ${services}/recorder/recorder_node.cpp
  LIBS derivlab::service derivlab::mcap derivlab::config_proto derivlab::version
  DEFINES DERIVLAB_FUZZ_RECORDER
  INCLUDES ${services}/recorder ${PROJECT_BINARY_DIR}/services/recorder)
derivlab_fuzzer(fuzz_config_controller SOURCES config_fuzz.cpp ${services}/controller/controller_node.cpp
  LIBS fuzz_lab_parts derivlab::msg derivlab::pendulum derivlab::service derivlab::config
       derivlab::config_proto
  DEFINES DERIVLAB_FUZZ_CONTROLLER INCLUDES ${services}/controller)
derivlab_fuzzer(fuzz_config_diagnosis SOURCES config_fuzz.cpp ${services}/diagnosis/diagnosis_node.cpp
  LIBS fuzz_lab_parts derivlab::msg derivlab::pendulum derivlab::service derivlab::config
       derivlab::config_proto
  DEFINES DERIVLAB_FUZZ_DIAGNOSIS INCLUDES ${services}/diagnosis)
derivlab_fuzzer(fuzz_config_monitor SOURCES config_fuzz.cpp
  LIBS derivlab::monitor_settings DEFINES DERIVLAB_FUZZ_MONITOR)
derivlab_fuzzer(fuzz_config_deployment SOURCES config_fuzz.cpp
  LIBS fuzz_lab_parts DEFINES DERIVLAB_FUZZ_DEPLOYMENT)

# derivlab-estimator's estimator-control requests against its variant bank.
derivlab_fuzzer(fuzz_variant_control SOURCES variant_control_fuzz.cpp
  ${services}/estimator/control_request.cpp
  LIBS derivlab::estimator derivlab::msg_validate INCLUDES ${services}/estimator)
derivlab_fuzzer(fuzz_csv SOURCES csv_fuzz.cpp LIBS derivlab::analysis derivlab::estimator)
derivlab_fuzzer(fuzz_streaming SOURCES streaming_fuzz.cpp LIBS derivlab::estimator)
derivlab_fuzzer(fuzz_msg_validate SOURCES msg_validate_fuzz.cpp LIBS derivlab::msg_validate)
derivlab_fuzzer(fuzz_mcap SOURCES mcap_fuzz.cpp LIBS derivlab::mcap)

# Writes the binary seed corpora (not run by ctest; its outputs are committed in corpus/).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE derivlab::mcap derivlab::msg)
