# Unit tests of the pendulum lab's plain libraries (no DDS).
derivlab_gtest(pendulum_model_test SOURCES model_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_trajectory_test SOURCES trajectory_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_lqr_test SOURCES lqr_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_diagnosis_test SOURCES diagnosis_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_controller_test SOURCES controller_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_score_test SOURCES score_test.cpp LIBS derivlab::pendulum LABELS pendulum)
derivlab_gtest(pendulum_scenario_test SOURCES scenario_test.cpp LIBS derivlab::pendulum LABELS pendulum TIMEOUT 600)
# The `derivlab scenario` command end to end (runs the real binary).
derivlab_gtest(pendulum_cli_test SOURCES cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS pendulum TIMEOUT 600)
add_dependencies(pendulum_cli_test derivlab derivlab-plant derivlab-estimator derivlab-diagnosis derivlab-controller
                 derivlab-monitor)
# derivlab-diagnosis as a separate process over DDS (domains 61-64).
derivlab_gtest(pendulum_diagnosis_service_test SOURCES diagnosis_service_test.cpp
               LIBS derivlab::pendulum derivlab::msg derivlab::dds derivlab::process LABELS pendulum TIMEOUT 300)
add_dependencies(pendulum_diagnosis_service_test derivlab-diagnosis)
# derivlab-controller as a separate process over DDS against a test plant or derivlab-plant (domains 64-65,
# 94-96).
derivlab_gtest(pendulum_controller_service_test SOURCES controller_service_test.cpp
               LIBS derivlab::msg derivlab::dds derivlab::process LABELS pendulum TIMEOUT 300)
add_dependencies(pendulum_controller_service_test derivlab-controller derivlab-plant)
# The whole lab as processes (real derivlab-plant in lockstep, estimators, diagnosis,
# controller) through `derivlab scenario`; one ctest test per case, domains 66-77, in parallel.
derivlab_gtest(pendulum_closed_loop_test SOURCES closed_loop_service_test.cpp
               LIBS nlohmann_json::nlohmann_json LABELS pendulum TIMEOUT 600)
add_dependencies(pendulum_closed_loop_test derivlab derivlab-plant derivlab-estimator derivlab-diagnosis
                 derivlab-controller derivlab-monitor)
# deploy/lab/pendulum.textproto with `derivlab lab up` (REALTIME, domain 78).
derivlab_gtest(pendulum_lab_up_test SOURCES lab_up_test.cpp LABELS pendulum TIMEOUT 300)
add_dependencies(pendulum_lab_up_test derivlab derivlab-plant derivlab-estimator derivlab-diagnosis
                 derivlab-controller derivlab-monitor)
# The real-time swing-up 20 times with one core kept busy by the test (domain 91); long:
# about 20 s per run here, label `long`.
derivlab_gtest(pendulum_realtime_under_load_test SOURCES realtime_under_load_test.cpp
               LIBS nlohmann_json::nlohmann_json LABELS pendulum long TIMEOUT 1800)
add_dependencies(pendulum_realtime_under_load_test derivlab derivlab-plant derivlab-estimator derivlab-diagnosis
                 derivlab-controller derivlab-monitor)
