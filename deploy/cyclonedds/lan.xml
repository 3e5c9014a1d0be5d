<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration for a real network (several hosts on one LAN). DOCUMENTATION AND
     DEPLOYMENT ONLY: no test, benchmark or demo in this repository uses it (they are loopback-only,
     see cyclonedds/loopback.xml).

     Pick the interface explicitly: by default Cyclone takes the first up, multicast-capable,
     non-loopback interface, which on a multi-homed host may be the wrong one. Set
       FRAMEGRAPH_DDS_INTERFACE=eth0   (an interface name; to select by address instead, write
                                        address="192.168.10.5" in place of name="...")
     in the environment of every participant; Cyclone expands ${...} in its configuration.
     (Checked here inside a private network namespace with a veth pair: framegraphd on one end,
     `framegraph health` on the other, discovery by multicast.)

     Discovery uses SPDP multicast on 239.255.0.1 (Cyclone's default) on that interface. Where
     multicast is blocked (many Wi-Fi networks, most Kubernetes pod networks, cloud VPCs), set
     AllowMulticast to false and list the peers' addresses below instead; see docs/deploy.md.

     Use: CYCLONEDDS_URI=file:///etc/framegraph/cyclonedds.xml (or --cyclone-config FILE), and the
     same DDS domain id (--domain / FRAMEGRAPH_DOMAIN) on every host. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${FRAMEGRAPH_DDS_INTERFACE}" multicast="default"/>
      </Interfaces>
      <!-- "spdp" would keep multicast for discovery only and send user data unicast; "true" also
           multicasts data to several readers at once (the transform topics have many readers). -->
      <AllowMulticast>true</AllowMulticast>
      <!-- Large transform batches: stay below a typical 1500-byte MTU per fragment. -->
      <MaxMessageSize>1400B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>
      <!-- Without multicast, list every host that runs a participant (names or addresses), e.g.
      <Peers>
        <Peer address="framegraph-server.lan"/>
        <Peer address="192.168.10.21"/>
      </Peers>
      -->
    </Discovery>
  </Domain>
</CycloneDDS>
