<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS with iceoryx shared memory (RouDi must run: iox-roudi -c config/roudi.toml,
     as the same user). Samples between processes on this machine go through shared memory
     when the topic QoS allows it (reliable, volatile, keep-last; see rt/README.md); the rest,
     and discovery, use UDP on loopback as in cyclonedds.xml. lo has no
     MULTICAST flag here, so discovery is unicast to 127.0.0.1 (participant indices are
     allocated automatically; every process of a test uses its own domain id). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <SharedMemory>
      <Enable>true</Enable>
      <LogLevel>warn</LogLevel>
    </SharedMemory>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
