# The docker-compose lab deployment, exercised for real: builds the image, runs the host-network
# lab in a Docker engine started by hand, crashes an estimator and checks the restart policy.
# Needs root and Debian's archive (it installs docker.io, docker-compose, debootstrap). Measured
# on the loaded 2-core dev machine: about 1 min with every layer cached, 9.5 min when the
# sources changed (the compile), 8 min from a cold cache (23 min while the machine was busy).
# It runs alone (it starts its own engine).
add_test(NAME deploy.compose
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(deploy.compose PROPERTIES
  TIMEOUT 1800
  LABELS deploy
  RUN_SERIAL TRUE
  ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_COMPOSE_DOMAIN=100")
