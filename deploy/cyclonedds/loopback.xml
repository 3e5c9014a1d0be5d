<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration for one host: the same as the one framegraphd and the framegraph CLI
     embed (transport/src/domain.cc). Every participant binds to the loopback interface only, with
     no multicast; discovery is unicast to 127.0.0.1 over the participant-index port range.

     Use it with containers on the host network (compose.yaml, k8s/pod-test.yaml) or wherever the
     process should not reach the LAN:
       CYCLONEDDS_URI=file:///etc/framegraph/cyclonedds.xml   (or --cyclone-config FILE)
     The domain id is not set here ("any"): every binary takes it from --domain / the config. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Each participant on the host takes its own port pair; unicast discovery probes the
           indices 0..MaxAutoParticipantIndex on 127.0.0.1, so this bounds the participants per
           domain on one host (server, demo, checker, probes, load-test clients). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
