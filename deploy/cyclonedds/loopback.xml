<?xml version="1.0" encoding="UTF-8"?>
<!-- Toehold default: every participant on loopback, unicast only, peers found
     at 127.0.0.1 through participant-index ports. Override with CYCLONEDDS_URI. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <!-- How long a participant that stopped talking counts as there: a service
           killed with SIGKILL holds its writers this long, and its restarted
           successor's samples are refused as a second writer's until then.
           Cyclone's default is 10 s; 3 s is above the 2 s the stalled-recorder
           test stops the recorder for (restart_Controller: 11.3 s against
           18.2 s with the default). multihost.xml keeps 10 s for real links. -->
      <LeaseDuration>3s</LeaseDuration>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default"/>
    </Internal>
  </Domain>
</CycloneDDS>
