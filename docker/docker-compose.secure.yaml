# DDS Security override: every container of the Chen A/B and pendulum labs joins the domain with
# its role's identity from a folder `derivlab security init` made, through the Cyclone profile
# deploy/cyclonedds/lab-secure.xml (Cyclone's built-in authentication, access control and
# cryptography plugins, from Debian's libddsc0debian in the image). Put it last:
#
#   derivlab security init out/security
#   DERIVLAB_SECURITY_DIR=$PWD/out/security DERIVLAB_NETWORK_PROFILE=loopback.xml \
#     docker-compose -f docker/docker-compose.yaml -f docker/docker-compose.host.yaml \
#                    -f docker/docker-compose.secure.yaml up -d
#
# DERIVLAB_NETWORK_PROFILE is the network profile in deploy/cyclonedds/ the security fragment is
# added to (default lab-network.xml; loopback.xml with the host override).

x-secure-env: &secure-env
  CYCLONEDDS_URI: file:///etc/derivlab/cyclonedds/${DERIVLAB_NETWORK_PROFILE:-lab-network.xml},file:///etc/derivlab/cyclonedds/lab-secure.xml

x-secure: &secure
  volumes:
    - ../deploy:/etc/derivlab:ro
    - ${DERIVLAB_SECURITY_DIR:?set DERIVLAB_SECURITY_DIR to a folder made by derivlab security init}:/etc/derivlab-security:ro

services:
  monitor:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/monitor}
  est-m1:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/estimator}
  est-m2:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/estimator}
  plant:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/plant}
  pendulum-monitor:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/monitor}
  pendulum-est:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/estimator}
  pendulum-est-backup:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/estimator}
  pendulum-diagnosis:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/diagnosis}
  pendulum-controller:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/controller}
  pendulum-plant:
    <<: *secure
    environment: {<<: *secure-env, DERIVLAB_SECURITY_IDENTITY: /etc/derivlab-security/plant}
