<?xml version="1.0" encoding="UTF-8"?>
<!--
  derivlab's loopback Cyclone DDS profile: every process and test on a development or CI machine
  uses it through CYCLONEDDS_URI=file://.../deploy/cyclonedds/loopback.xml.
  Interface lo only, no multicast (lo has no MULTICAST flag here), unicast discovery to 127.0.0.1.
  Participant indices are assigned automatically; a lab of a dozen processes, plus tools such as
  ddsperf, fits below MaxAutoParticipantIndex.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
