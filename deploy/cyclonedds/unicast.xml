<?xml version="1.0" encoding="UTF-8"?>
<!--
  hmr-fleet, Cyclone DDS 0.10: discovery without multicast, by unicast to a list of peers.
  For networks that drop multicast (many Wi-Fi and cloud networks) and for a fleet on one machine.

    CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/unicast.xml build/bin/...

  Other hosts (docs/protocol.md, "Discovery configs"): set HMR_DDS_ADDRESS to this host's own
  address on the shared network, and add one Peer per other host, either below or appended to
  CYCLONEDDS_URI without editing this file:

    HMR_DDS_ADDRESS=10.0.0.5 \
    CYCLONEDDS_URI="file://$PWD/deploy/cyclonedds/unicast.xml,<Discovery><Peers><Peer Address=\"10.0.0.6\"/></Peers></Discovery>"
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- The address this process advertises to its peers: loopback unless told otherwise. -->
      <Interfaces>
        <NetworkInterface address="${HMR_DDS_ADDRESS:-127.0.0.1}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Without multicast, a process can only be found at a predictable port, which comes
           from its participant index: 7410 + 250 * domain + 2 * index (+1 for data). "auto"
           takes the first free index on this host below MaxAutoParticipantIndex, and peers are
           pinged on the ports of all those indices. Cyclone's default, 9, refuses the 10th
           process on a host ("Failed to find a free participant index"). 120 admits indices
           0..119, whose ports end at 7649 + 250 * domain, just below the next domain's block:
           up to 120 processes per host (the fleet runs 90), each pinging 120 ports per peer. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
      <Peers>
        <!-- Every process on this host; add <Peer Address="host-or-ip"/> for each other host. -->
        <Peer Address="127.0.0.1"/>
      </Peers>
      <!-- A participant is dropped 10 s after its last sign of life (a killed process, a cut
           cable); it announces itself every 2 s, so five announcements in a row must be lost.
           A late starter is found at once: it pings every port when it starts. Robots' states
           have their own 3 s liveliness lease (hmr/topics.hpp). -->
      <LeaseDuration>10 s</LeaseDuration>
      <SPDPInterval>2 s</SPDPInterval>
    </Discovery>
    <!-- As in multicast.xml: one receive thread, delivery straight into the readers. -->
    <Internal>
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
      <SynchronousDeliveryPriorityThreshold>0</SynchronousDeliveryPriorityThreshold>
      <!-- Periodic heartbeats every 500 ms instead of Cyclone's 100 ms. Without multicast, a
           reliable writer heartbeats each matched reader apart and each answers with an
           acknowledgement: while 82 processes on 2 cores discover each other, the discovery
           writers' heartbeats and their acknowledgements were 98% of ~90 000 datagrams a second
           (tshark), receive buffers overflowed, participants' leases ran out and discovery began
           again (305 lease expiries seen by one agent). 80 agents up in 88 s instead of 522 s
           (docs/protocol.md, "Discovery configs"). A lost sample is still asked for as soon as
           the writer's next sample shows the gap; only a last sample lost waits for a heartbeat. -->
      <HeartbeatInterval min="20 ms" minsched="500 ms" max="8 s">500 ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
