<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the vehicle without shared memory (RouDi not running): the same as
     cyclonedds-deploy.xml but UDP only. With SharedMemory enabled and no RouDi, participant
     creation blocks for 60 s and aborts, so the processes switch to this file when the RouDi
     probe fails (config/rt-deploy.yaml: udp_config). UDP on the vehicle's real interface, so a
     ground station or the PX4 uXRCE-DDS agent on the same link can join. Set the interface
     name to the one the autopilot link uses (here the Orin's wired Ethernet, eth0). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0" priority="default" multicast="default"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
