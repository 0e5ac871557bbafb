<?xml version="1.0" encoding="UTF-8"?>
<!--
  hmr-fleet, Cyclone DDS 0.10: discovery by multicast, Cyclone's default, written out so the
  choices are visible. Every process on every host of the network that joins the same domain id
  finds the others; no list of peers.

    CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/multicast.xml build/bin/...

  Needs an interface where multicast works (not loopback: "lo" has no MULTICAST flag on Linux).
  Otherwise use unicast.xml. See docs/protocol.md, "Discovery configs".
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- The first multicast-capable, non-loopback interface; name one with
           <NetworkInterface name="eth0"/> on multi-homed hosts. -->
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>default</AllowMulticast>
    </General>
    <Discovery>
      <!-- Multicast needs no predictable port: "none" gives each process arbitrary unicast
           ports, so there is no limit on processes per host (90 agents and more). -->
      <ParticipantIndex>none</ParticipantIndex>
      <LeaseDuration>10 s</LeaseDuration>
      <SPDPInterval>2 s</SPDPInterval>
    </Discovery>
    <!-- Fewer hand-offs between threads: one receive thread instead of three, and samples go
         from it straight into the readers rather than through a delivery queue thread. With
         80 agents on 2 cores every wakeup counts: allocation latency (hmr_latency_benchmark)
         median 65 -> 37 ms, POSTs in a burst 10 -> 200 per second. -->
    <Internal>
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
      <SynchronousDeliveryPriorityThreshold>0</SynchronousDeliveryPriorityThreshold>
    </Internal>
  </Domain>
</CycloneDDS>
