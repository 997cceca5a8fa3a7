# derivlab's lab as containers: the real lab's deployment (bridge network, multicast discovery).
#
#   docker-compose -f docker/docker-compose.yaml up -d --build     (on the lab's own hosts)
#
# On development and CI machines NEVER start this file alone: add the host-network override,
#   docker-compose -f docker/docker-compose.yaml -f docker/docker-compose.host.yaml up -d
# which puts every container on the host's network with the loopback Cyclone DDS profile.
# See docker/README.md. docker-compose 1.29 (Debian 12) syntax; paths are relative to docker/.
#
# One image (docker/Dockerfile) runs every service. Each service reads its config from the
# repository's deploy/ folder, mounted read-only at /etc/derivlab: the same files
# `derivlab lab up deploy/lab/chen-ab.textproto` starts the lab with.

x-derivlab: &derivlab
  image: derivlab:${DERIVLAB_TAG:-latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  # A crashed service (non-zero exit, killed by a signal) comes back by itself; `docker-compose
  # stop`/`down` stops it for good.
  restart: unless-stopped
  environment: &derivlab-env
    CYCLONEDDS_URI: file:///etc/derivlab/cyclonedds/lab-network.xml
    DERIVLAB_DOMAIN: ${DERIVLAB_DOMAIN:-0}
  volumes:
    - ../deploy:/etc/derivlab:ro
  healthcheck: &derivlab-health
    test: ["CMD", "derivlab-healthcheck"]
    interval: 5s
    timeout: 3s
    retries: 3
    start_period: 5s
  stop_grace_period: 10s

services:
  plant:
    <<: *derivlab
    command: [derivlab-plant, --config, /etc/derivlab/config/plant.textproto]

  # The two estimator variants of the A/B comparison, each in its own container (its own process,
  # as `derivlab lab up` runs them): M = j and M = j+1 for the same window.
  estimator-a:
    <<: *derivlab
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-a.textproto]

  estimator-b:
    <<: *derivlab
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-b.textproto]

  monitor:
    <<: *derivlab
    command: [derivlab-monitor, --config, /etc/derivlab/config/monitor.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_OUT: /var/lib/derivlab/reports
    volumes:
      - ../deploy:/etc/derivlab:ro
      # The monitor's report.json, CSV and plots, on the host. The folder must be writable by
      # the image's user (uid 10001).
      - ${DERIVLAB_REPORTS_DIR:-../out/lab}:/var/lib/derivlab/reports

  # The pendulum lab's services (issue 4): enable once derivlab-diagnosis and
  # derivlab-controller exist.
  # diagnosis:
  #   <<: *derivlab
  #   command: [derivlab-diagnosis, --config, /etc/derivlab/config/diagnosis.textproto]
  # controller:
  #   <<: *derivlab
  #   command: [derivlab-controller, --config, /etc/derivlab/config/controller.textproto]

networks:
  # The lab's bridge network; Cyclone DDS discovers participants by multicast inside it
  # (deploy/cyclonedds/lab-network.xml).
  default:
    name: derivlab-lab
    driver: bridge
