# Scrapes the Chen A/B lab of docker/docker-compose.yaml on the lab's bridge network: the
# targets are the compose services by name, on the ports of their DERIVLAB_METRICS_PORT.
global:
  scrape_interval: 5s
  evaluation_interval: 15s
scrape_configs:
  - job_name: derivlab
    static_configs:
      - targets: ["monitor:9101", "est-m1:9102", "est-m2:9103", "plant:9104", "recorder:9105"]
