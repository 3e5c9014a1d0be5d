<?xml version="1.0" encoding="UTF-8"?>
<!-- A LAN variant for a real deployment. NEVER used by tests (tests are loopback only).
     Use:  CYCLONEDDS_URI=file:///etc/framegraph/lan.xml framegraphd
       or  framegraphd --cyclone-config /etc/framegraph/lan.xml
     Edit the interface name (or use address="192.168.1.10") and, where multicast is not wanted
     or not routed, list the peers explicitly and set AllowMulticast to false.
     ROS 2 nodes talk to framegraphd when they share its domain id and network settings. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="eth0" priority="default" multicast="default"/></Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>200</MaxAutoParticipantIndex>
      <!-- Unicast discovery instead of (or besides) multicast SPDP:
      <Peers><Peer address="192.168.1.20"/><Peer address="192.168.1.21"/></Peers> -->
    </Discovery>
  </Domain>
</CycloneDDS>
