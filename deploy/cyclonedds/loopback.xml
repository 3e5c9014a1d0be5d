<?xml version="1.0" encoding="UTF-8"?>
<!-- framegraph's embedded default (transport/src/domain.cc, EmbeddedLoopbackConfig): loopback only,
     no multicast, unicast discovery to 127.0.0.1. Every framegraph binary uses exactly this when
     neither a Cyclone config file (--cyclone-config / cyclone_config_file) nor CYCLONEDDS_URI is
     given. MaxAutoParticipantIndex bounds how many participants may share one domain on one host:
     160 leaves room for the load tests (64 clients + server + publishers). -->
<CycloneDDS xmlns="https://cdds.io/config">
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
