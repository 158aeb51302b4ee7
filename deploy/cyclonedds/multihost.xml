<?xml version="1.0" encoding="UTF-8"?>
<!-- Toehold across hosts (a plant or robot bridge on one computer, the
     control services on another): unicast only, peers found at the hosts'
     addresses through participant-index ports. The services take it when
     TOEHOLD_DDS_PEERS lists every host's address (comma-separated, this
     host's too) and TOEHOLD_DDS_INTERFACE names this host's address or
     interface; both are added to this file (toehold::dds::MultiHostFragment).
     Override with CYCLONEDDS_URI. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default"/>
    </Internal>
  </Domain>
</CycloneDDS>
