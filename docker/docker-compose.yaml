# derivlab's Chen A/B lab as containers: the real lab's deployment (bridge network, Cyclone DDS
# multicast discovery).
#
#   docker-compose -f docker/docker-compose.yaml up -d --build     (on the lab's own hosts)
#
# On development and CI machines NEVER start this file alone: add the host-network override,
#   docker-compose -f docker/docker-compose.yaml -f docker/docker-compose.host.yaml up -d
# which puts every container on the host's network with the loopback Cyclone DDS profile.
# See docker/README.md. docker-compose 1.29 (Debian 12) syntax; paths are relative to docker/.
#
# One image (docker/Dockerfile) runs every service, one container per process of
# deploy/lab/chen-ab.textproto (the file `derivlab lab up` starts), with the same config files:
# the repository's deploy/ folder is mounted read-only at /etc/derivlab. Each container's
# DERIVLAB_SERVICE_NAME is the name in its config: the services use it as their DDS name and the
# healthcheck (derivlab-health) looks for that service's health samples.

x-derivlab: &derivlab
  image: derivlab:${DERIVLAB_TAG:-latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    args:
      # More executables in the image, e.g. "derivlab" (the CLI, for hot swap).
      DERIVLAB_EXTRA_TARGETS: ${DERIVLAB_EXTRA_TARGETS:-}
  # A crashed service (non-zero exit, killed by a signal) is restarted by the engine;
  # `docker-compose stop`/`down` stops it for good.
  restart: unless-stopped
  volumes:
    - ../deploy:/etc/derivlab:ro
  # Healthy = the service publishes fresh health on DDS in state "running" (not starting,
  # degraded, stopping, silent or gone).
  healthcheck:
    test: ["CMD", "derivlab-health", "--timeout-s", "5"]
    interval: 10s
    timeout: 8s
    retries: 3
    start_period: 20s
  stop_grace_period: 15s

x-env: &derivlab-env
  CYCLONEDDS_URI: file:///etc/derivlab/cyclonedds/lab-network.xml
  DERIVLAB_DOMAIN: ${DERIVLAB_DOMAIN:-0}

services:
  # Compares every estimator variant against the plant's ground truth; prints its table every
  # second (docker-compose logs monitor) and writes report.json, aligned.csv and the plots into
  # the reports volume when it stops.
  monitor:
    <<: *derivlab
    command: [derivlab-monitor, --config, /etc/derivlab/config/monitor-chen.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: monitor
      DERIVLAB_OUT: /var/lib/derivlab/reports
    volumes:
      - ../deploy:/etc/derivlab:ro
      # On the host; must be writable by the image's user (uid 10001).
      - ${DERIVLAB_REPORTS_DIR:-../out/lab}:/var/lib/derivlab/reports
    # The final report and its plots take a few seconds after SIGTERM.
    stop_grace_period: 60s

  # The two estimator variants of the A/B comparison, each its own process and container:
  # M = j = 1 (variant m1) and M = j+1 = 2 (variant m2), first derivative of x1, T = 50 ms.
  est-m1:
    <<: *derivlab
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-chen-m1.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: est-m1

  est-m2:
    <<: *derivlab
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-chen-m2.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: est-m2

  # Chen's oscillator in real time with sensor noise; started after its readers, as
  # chen-ab.textproto does, so that they see its stream from the first sample.
  plant:
    <<: *derivlab
    command: [derivlab-plant, --config, /etc/derivlab/config/plant-chen.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: chen
    depends_on: [monitor, est-m1, est-m2]

  # The pendulum lab (issue 4), once deploy/lab/pendulum.textproto and its plant and estimator
  # configs exist (derivlab-diagnosis and derivlab-controller do; their configs are in
  # deploy/config): add the pendulum plant and estimator containers like the ones above, these
  # two, their targets to DERIVLAB_TARGETS in docker/Dockerfile and `*host` entries to
  # docker-compose.host.yaml. Diagnosis and controller end by themselves after one run (exit 0),
  # so they restart on failure only:
  # diagnosis:
  #   <<: *derivlab
  #   restart: on-failure
  #   command: [derivlab-diagnosis, --config, /etc/derivlab/config/diagnosis-pendulum.textproto]
  #   environment: {<<: *derivlab-env, DERIVLAB_SERVICE_NAME: diagnosis}
  # controller:
  #   <<: *derivlab
  #   restart: on-failure
  #   command: [derivlab-controller, --config, /etc/derivlab/config/controller-pendulum.textproto]
  #   environment: {<<: *derivlab-env, DERIVLAB_SERVICE_NAME: controller}

networks:
  # The lab's bridge network; Cyclone DDS discovers the participants by multicast inside it
  # (deploy/cyclonedds/lab-network.xml).
  default:
    name: derivlab-lab
    driver: bridge
