<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only Cyclone DDS config for load runs (docs/conventions.md, "Network: loopback only"): no multicast, unicast
     discovery to 127.0.0.1, and room for 64 clients + the server + the publisher + consumers
     (each participant takes one auto participant index). -->
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
