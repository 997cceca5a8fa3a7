# The docker-compose lab deployment, exercised for real: builds the image, runs the host-network
# Chen lab in a Docker engine started by hand (domain 100), crashes an estimator and checks the
# restart policy, then runs the pendulum lab (profile "pendulum", domain 101) through its one
# experiment and checks the diagnosis and the controller's outcome. Needs root and Debian's
# archive (it installs docker.io, docker-compose, debootstrap). Measured on the 2-core dev
# machine: about 1 min with every layer cached (62 s, of which the pendulum phase 18 s), 7.5 min
# when the sources changed (441 s: the compile, 373 s), 10 min from a cold cache at load 1-3
# (616 s before the pendulum lab; 23 min while the machine was busy).
# It runs alone (it starts its own engine). The pendulum phase follows the lab's events with the
# build's own `derivlab lab events` (DERIVLAB_BIN_DIR).
add_test(NAME deploy.compose
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(deploy.compose PROPERTIES
  TIMEOUT 1800
  LABELS deploy
  RUN_SERIAL TRUE
  ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_COMPOSE_DOMAIN=100;DERIVLAB_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
