<?xml version="1.0" encoding="UTF-8"?>
<!--
  derivlab's lab network Cyclone DDS profile: the real lab's multicast discovery profile.
  It is what docker/docker-compose.yaml gives every container on the lab's own hosts: the
  containers sit on the compose bridge network "derivlab-lab", and their participants find each
  other by SPDP multicast on that network (Cyclone's default discovery address 239.255.0.1).

  NEVER start it on a development or CI machine: there, traffic may go to loopback only, and the
  host-network override (docker/docker-compose.host.yaml) replaces it with loopback.xml.

  The interface is the container's own (autodetermined: eth0 on the bridge network). On a host
  network with several interfaces, set DERIVLAB_DDS_INTERFACE to the lab network's interface
  name (Cyclone expands ${VAR:-default} in its configuration).

  Reliability timing for a lossy network: a reader NACKs what a heartbeat shows missing after
  10 ms instead of Cyclone's 100 ms (NackDelay), and a writer with unacknowledged samples asks
  for acknowledgements every 20 ms instead of 100 ms (HeartbeatInterval; no data, no
  heartbeats). A lost packet is then repaired within tens of milliseconds rather than hundreds,
  which keeps a lockstep loop going and a 1 kHz stream's repair within its writer's history
  (dds::EstimateHistoryDepth) even when the repair itself is lost a few times.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${DERIVLAB_DDS_INTERFACE:-eth0}"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Internal>
      <HeartbeatInterval min="5 ms" minsched="10 ms" max="8 s">20 ms</HeartbeatInterval>
      <NackDelay>10 ms</NackDelay>
    </Internal>
  </Domain>
</CycloneDDS>
