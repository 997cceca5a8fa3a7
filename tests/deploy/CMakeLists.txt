# The docker-compose lab deployment, exercised for real: builds the image, runs the host-network
# Chen lab in a Docker engine started by hand (domain 100), crashes an estimator and checks the
# restart policy, then runs the pendulum lab (profile "pendulum", domain 101) through its one
# experiment and checks the diagnosis and the controller's outcome. Needs root and Debian's
# archive (it installs docker.io, docker-compose, debootstrap). Measured on the 2-core dev
# machine: about 1 min with every layer cached (62 s, of which the pendulum phase 18 s), 7.5 min
# when the sources changed (441 s: the compile, 373 s), 10 min from a cold cache at load 1-3
# (616 s before the pendulum lab; 23 min while the machine was busy).
# ctest runs it in two parts. deploy.compose_image installs, validates, builds and checks the
# image with one compile job, beside the other tests (it takes one slot like they do; the build
# is most of the test's time on a fresh machine). deploy.compose then runs the whole script
# alone (it starts its own engine; its build finds every layer cached), with the same job count
# (a build argument: another value would rebuild). The pendulum phase follows the lab's events
# with the build's own `derivlab lab events` (DERIVLAB_BIN_DIR).
set(derivlab_compose_env "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_COMPOSE_DOMAIN=100"
    "DERIVLAB_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};DERIVLAB_COMPOSE_JOBS=1")
add_test(NAME deploy.compose_image COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(deploy.compose_image PROPERTIES
  TIMEOUT 3600
  LABELS deploy
  COST 8000
  RESOURCE_LOCK derivlab_docker_engine
  FIXTURES_SETUP derivlab_compose_image
  ENVIRONMENT "${derivlab_compose_env};DERIVLAB_COMPOSE_STOP_AFTER=image")
add_test(NAME deploy.compose
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(deploy.compose PROPERTIES
  TIMEOUT 1800
  LABELS deploy
  RUN_SERIAL TRUE
  RESOURCE_LOCK derivlab_docker_engine
  FIXTURES_REQUIRED derivlab_compose_image
  ENVIRONMENT "${derivlab_compose_env}")
