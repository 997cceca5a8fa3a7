# Prometheus for the lab (compose profile "metrics"), from Debian's own package like the
# project's image (docker/Dockerfile): no registry image. Context: docker/prometheus.
#
#   docker build -t derivlab-prometheus docker/prometheus
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
# policy-rc.d: the package's maintainer scripts must not start a daemon inside the build.
RUN printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d \
 && apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends prometheus \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /usr/sbin/policy-rc.d
# lab-network.yml: the bridge network's targets (service names); host-network.yml: 127.0.0.1.
COPY lab-network.yml host-network.yml /etc/derivlab-prometheus/
# A config Prometheus would refuse fails the build, not the lab.
RUN promtool check config /etc/derivlab-prometheus/lab-network.yml \
 && promtool check config /etc/derivlab-prometheus/host-network.yml
USER prometheus
CMD ["prometheus", "--config.file=/etc/derivlab-prometheus/lab-network.yml", \
     "--storage.tsdb.path=/var/lib/prometheus/metrics2"]
