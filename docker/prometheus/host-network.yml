# Scrapes the Chen A/B lab of docker/docker-compose.yaml with the host-network override
# (docker-compose.host.yaml): every container shares the host's loopback, so the targets are
# 127.0.0.1 and the ports of the services' DERIVLAB_METRICS_PORT (monitor 9101, est-m1 9102,
# est-m2 9103, plant 9104, recorder 9105).
global:
  scrape_interval: 5s
  evaluation_interval: 15s
scrape_configs:
  - job_name: derivlab
    static_configs:
      - targets: ["127.0.0.1:9101", "127.0.0.1:9102", "127.0.0.1:9103", "127.0.0.1:9104", "127.0.0.1:9105"]
