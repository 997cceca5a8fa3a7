# What the sanitized second tree builds: the fuzz harnesses (harnesses.cmake), the unit-test
# executables that run under ASan + UBSan (no DDS in them), and the folders both need.
set(DERIVLAB_FUZZ_HARNESSES
  fuzz_config_estimator fuzz_config_plant fuzz_config_monitor fuzz_config_recorder
  fuzz_config_controller fuzz_config_diagnosis fuzz_config_deployment
  fuzz_variant_control fuzz_csv fuzz_streaming fuzz_msg_validate fuzz_mcap)
set(DERIVLAB_SANITIZE_TESTS
  derivlab_estimator_tests derivlab_differentiator_tests derivlab_analysis_test
  derivlab_config_test derivlab_mcap_test derivlab_msg_validate_test derivlab_msg_test
  derivlab_chen_test derivlab_text_test derivlab_plot_test)
set(DERIVLAB_SANITIZE_COMPONENTS
  idl common/analysis common/chen common/config common/dds common/estimator common/lab
  common/mcap common/monitor common/msg common/pendulum common/plant common/plot common/process
  common/service common/text common/version
  services/controller services/diagnosis services/estimator services/plant services/recorder
  tests/analysis tests/chen tests/config tests/estimator tests/mcap tests/msg tests/plot
  tests/text tests/fuzz)
