# Host-network override: the only way the compose lab is ever started on development and CI
# machines (loopback traffic only there).
#
#   docker-compose -f docker/docker-compose.yaml -f docker/docker-compose.host.yaml up -d
#
# Every build and every service uses the host's network namespace (no bridge, no veth, no NAT),
# and every container gets the loopback Cyclone DDS profile (interface lo, no multicast, unicast
# discovery to 127.0.0.1), so the lab's DDS traffic stays on 127.0.0.1. The lab network's bridge
# is then used by no service and never created.

x-host: &host
  build:
    context: ..
    dockerfile: docker/Dockerfile
    network: host
  network_mode: host
  environment:
    CYCLONEDDS_URI: file:///etc/derivlab/cyclonedds/loopback.xml
    # /metrics on the host's loopback only (the services would bind 0.0.0.0 on the lab network).
    DERIVLAB_METRICS_BIND: 127.0.0.1
    DERIVLAB_METRICS_BIND: 127.0.0.1

services:
  monitor: *host
  est-m1: *host
  est-m2: *host
  plant: *host
  recorder: *host
  # The pendulum lab (profile "pendulum").
  pendulum-monitor: *host
  pendulum-est: *host
  pendulum-est-backup: *host
  pendulum-diagnosis: *host
  pendulum-controller: *host
  pendulum-plant: *host
  # Its own image (docker/prometheus), on the host's network: the targets are 127.0.0.1 there.
  prometheus:
    build:
      context: prometheus
      network: host
    network_mode: host
    command: [prometheus, --config.file=/etc/derivlab-prometheus/host-network.yml,
              --storage.tsdb.path=/var/lib/prometheus/metrics2, --web.listen-address=127.0.0.1:9090]
