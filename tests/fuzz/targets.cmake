# What the sanitized second tree builds: the fuzz harnesses (harnesses.cmake), the unit-test
# executables that run under ASan + UBSan (no DDS in them), and the folders both need.
set(DERIVLAB_FUZZ_HARNESSES
  fuzz_config_estimator fuzz_config_plant fuzz_config_monitor fuzz_config_recorder
  fuzz_config_controller fuzz_config_diagnosis fuzz_config_deployment
  fuzz_variant_control fuzz_csv fuzz_streaming fuzz_msg_validate fuzz_mcap)
# The unit tests of the libraries that take outside input (the estimator, configs, MCAP, the
# sample checks); the others (analysis, plot, chen, ...) are left out for build time: on the
# loaded 2-core machine each test file costs about a minute under the sanitizers.
set(DERIVLAB_SANITIZE_TESTS
  derivlab_estimator_tests derivlab_differentiator_tests derivlab_config_test
  derivlab_mcap_test derivlab_msg_validate_test derivlab_text_test)
set(DERIVLAB_SANITIZE_COMPONENTS
  idl common/analysis common/chen common/config common/dds common/estimator common/lab
  common/mcap common/monitor common/msg common/pendulum common/plant common/plot common/process
  common/service common/text common/version
  services/controller services/diagnosis services/estimator services/plant services/recorder
  tests/config tests/estimator tests/mcap tests/msg tests/text tests/fuzz)
