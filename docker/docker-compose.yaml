# derivlab's labs as containers: the real lab's deployment (bridge network, Cyclone DDS
# multicast discovery). A plain `up` starts the Chen A/B lab; the inverted-pendulum lab is the
# compose profile "pendulum" (services pendulum-*, its own DDS domain).
#
#   docker-compose -f docker/docker-compose.yaml up -d --build     (on the lab's own hosts)
#   docker-compose -f docker/docker-compose.yaml --profile pendulum up -d pendulum-plant
#
# On development and CI machines NEVER start this file alone: add the host-network override,
#   docker-compose -f docker/docker-compose.yaml -f docker/docker-compose.host.yaml up -d
# which puts every container on the host's network with the loopback Cyclone DDS profile.
# See docker/README.md. docker-compose 1.29 (Debian 12) syntax; paths are relative to docker/.
#
# One image (docker/Dockerfile) runs every service, one container per process of
# deploy/lab/chen-ab.textproto and deploy/lab/pendulum.textproto (the files `derivlab lab up`
# starts), with the same config files:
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
  # GET /metrics (Prometheus text format) of each Chen lab service, on its own port (below), so
  # that they do not collide on a shared host network; scraped by the "metrics" profile.
  DERIVLAB_METRICS_BIND: ${DERIVLAB_METRICS_BIND:-0.0.0.0}

# The pendulum lab's own DDS domain: the two labs can run at once without sharing topics.
x-pendulum-env: &pendulum-env
  CYCLONEDDS_URI: file:///etc/derivlab/cyclonedds/lab-network.xml
  DERIVLAB_DOMAIN: ${DERIVLAB_PENDULUM_DOMAIN:-1}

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
      DERIVLAB_METRICS_PORT: "9101"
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
      DERIVLAB_METRICS_PORT: "9102"

  est-m2:
    <<: *derivlab
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-chen-m2.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: est-m2
      DERIVLAB_METRICS_PORT: "9103"

  # Chen's oscillator in real time with sensor noise; started after its readers, as
  # chen-ab.textproto does, so that they see its stream from the first sample.
  plant:
    <<: *derivlab
    command: [derivlab-plant, --config, /etc/derivlab/config/plant-chen.textproto]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: chen
      DERIVLAB_METRICS_PORT: "9104"
    depends_on: [monitor, est-m1, est-m2, recorder]

  # Records every derivlab/* topic of the Chen lab into run.mcap in the reports volume (CDR as
  # on the wire, the IDL of each type, zstd chunks flushed every 0.5 s); derivlab inspect and
  # Foxglove open it. Started before the plant, so that it has the stream from the first
  # sample. A restart by the policy records into run-2.mcap, run-3.mcap, ... and keeps the
  # earlier file (keep_existing in recorder-compose.textproto).
  recorder:
    <<: *derivlab
    command: [derivlab-recorder, --config, /etc/derivlab/config/recorder-compose.textproto,
              --out, /var/lib/derivlab/reports/run.mcap]
    environment:
      <<: *derivlab-env
      DERIVLAB_SERVICE_NAME: recorder
      DERIVLAB_METRICS_PORT: "9105"
    volumes:
      - ../deploy:/etc/derivlab:ro
      - ${DERIVLAB_REPORTS_DIR:-../out/lab}:/var/lib/derivlab/reports

  # Prometheus (compose profile "metrics"), scraping the Chen lab's /metrics every 5 s
  # (docker/prometheus/*.yml); its image is Debian's `prometheus` package. Its web UI and API
  # on port 9090 of the lab network (not published on the host here: docker-compose 1.29 cannot
  # drop a `ports:` in the host-network override, where the engine refuses it; a site override
  # adds `ports: ["9090:9090"]`):
  #   docker-compose -f docker/docker-compose.yaml --profile metrics up -d
  prometheus:
    image: derivlab-prometheus:${DERIVLAB_TAG:-latest}
    profiles: [metrics]
    build:
      context: prometheus
    restart: unless-stopped
    depends_on: [monitor, est-m1, est-m2, plant, recorder]

  # ---- the inverted-pendulum lab (deploy/lab/pendulum.textproto), profile "pendulum" ---------
  # A REALTIME plant with a 20 % actuator loss (f_a = 0.8), two estimator processes, the
  # diagnosis, the controller and the monitor: one container per process of the lab file, with
  # its config files. Not started by a plain `up`; start it on its own with
  #   docker-compose -f docker/docker-compose.yaml --profile pendulum up -d pendulum-plant
  # (the plant depends on every other pendulum service) or together with the Chen lab with
  # `--profile pendulum up -d`. It has its own DDS domain (DERIVLAB_PENDULUM_DOMAIN, default 1),
  # so the two labs never see each other's topics, and its own reports folder.
  #
  # Restart policies: the monitor and the estimators run until stopped and are restarted after
  # a crash like the Chen lab's services (a restarted "est" resumes on the live stream; the
  # controller meanwhile runs on est-backup's variants). The plant, the diagnosis and the
  # controller run ONE experiment and end by themselves with exit 0 (the plant on the
  # controller's MODE_STOP, the diagnosis after its fault report, the controller after the
  # stabilisation), so they have `restart: "no"`, and not on-failure either: a restarted plant
  # would start a second experiment from t = -2 s (hanging at rest, same seed) that no
  # controller drives and no diagnosis watches, and the monitor would mix both runs in one
  # report; a restarted diagnosis has missed the side-step samples (volatile topics) and can
  # never report; a restarted controller would join a plant that is mid swing-up or already
  # stopped. A failed run shows as a non-zero exit code in `ps`; run the lab again.
  pendulum-monitor:
    <<: *derivlab
    profiles: [pendulum]
    command: [derivlab-monitor, --config, /etc/derivlab/config/monitor-pendulum.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: monitor
      DERIVLAB_OUT: /var/lib/derivlab/reports
    volumes:
      - ../deploy:/etc/derivlab:ro
      # On the host; must be writable by the image's user (uid 10001).
      - ${DERIVLAB_PENDULUM_REPORTS_DIR:-../out/pendulum-lab}:/var/lib/derivlab/reports
    stop_grace_period: 60s

  # "est": the diagnosis' variants diag-x/diag-phi (M = 2, T = 0.16 s), the controller's
  # vel-x/vel-phi (M = 2, T = 0.05 s) and fig4-phi; "est-backup": the controller's backup
  # vel-x-slow/vel-phi-slow (M = 2, T = 0.08 s) in a process of its own.
  pendulum-est:
    <<: *derivlab
    profiles: [pendulum]
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-pendulum.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: est

  pendulum-est-backup:
    <<: *derivlab
    profiles: [pendulum]
    command: [derivlab-estimator, --config, /etc/derivlab/config/estimator-pendulum-backup.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: est-backup

  # Isolates and sizes the fault from the side-step (decision at t = -0.22 s), publishes one
  # fault report and exits 0 (exit_after_report); `docker-compose logs pendulum-diagnosis`
  # shows "fault report at t = -0.220 s: actuator (estimate 0.8...)".
  pendulum-diagnosis:
    <<: *derivlab
    profiles: [pendulum]
    restart: "no"
    command: [derivlab-diagnosis, --config, /etc/derivlab/config/diagnosis-pendulum.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: diagnosis

  # LQR from the estimators' velocities, compensating the reported fault; offers its command
  # writer once both estimator processes matched, stops the plant (MODE_STOP) after 5 s of
  # stabilisation and exits 0: "finished in phase stabilise after ... commands".
  pendulum-controller:
    <<: *derivlab
    profiles: [pendulum]
    restart: "no"
    command: [derivlab-controller, --config, /etc/derivlab/config/controller-pendulum-realtime.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: controller

  # The pendulum, REALTIME, f_a = 0.8; its config names its controller "controller". Started
  # after every reader, as start_delay_s does in the lab file; it also waits itself for its
  # 4 measurement readers and the monitor's truth reader (wait_for_subscribers, 30 s).
  pendulum-plant:
    <<: *derivlab
    profiles: [pendulum]
    restart: "no"
    command: [derivlab-plant, --config, /etc/derivlab/lab/pendulum-plant-actuator.textproto]
    environment:
      <<: *pendulum-env
      DERIVLAB_SERVICE_NAME: plant
    depends_on: [pendulum-monitor, pendulum-est, pendulum-est-backup, pendulum-diagnosis,
                 pendulum-controller]

networks:
  # The lab's bridge network; Cyclone DDS discovers the participants by multicast inside it
  # (deploy/cyclonedds/lab-network.xml).
  default:
    name: derivlab-lab
    driver: bridge
