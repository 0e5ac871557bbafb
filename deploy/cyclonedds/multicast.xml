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
  </Domain>
</CycloneDDS>
