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
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${DERIVLAB_DDS_INTERFACE:-eth0}"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
  </Domain>
</CycloneDDS>
