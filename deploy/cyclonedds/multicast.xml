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
      <LeaseDuration>30 s</LeaseDuration>
      <SPDPInterval>5 s</SPDPInterval>
    </Discovery>
    <!-- Addressed traffic on groups of its own: a bid goes to its auctioneer's group partition
         (auctioneers/CL<k>/G<g>), an offer or reply to a class partition (auctioneers/CL<k>).
         On the domain's one multicast group every process would receive and drop each of them;
         on these, only the processes with a reader in the partition join (docs/protocol.md,
         "multicast.xml"). Classes beyond CL3 (other fleet files) fall back to the domain's group. -->
    <Partitioning>
      <NetworkPartitions>
        <NetworkPartition Name="bids-CL0-G0" Address="239.255.1.1"/>
        <NetworkPartition Name="bids-CL0-G1" Address="239.255.1.2"/>
        <NetworkPartition Name="bids-CL0-G2" Address="239.255.1.3"/>
        <NetworkPartition Name="bids-CL0-G3" Address="239.255.1.4"/>
        <NetworkPartition Name="bids-CL1-G0" Address="239.255.1.5"/>
        <NetworkPartition Name="bids-CL1-G1" Address="239.255.1.6"/>
        <NetworkPartition Name="bids-CL1-G2" Address="239.255.1.7"/>
        <NetworkPartition Name="bids-CL1-G3" Address="239.255.1.8"/>
        <NetworkPartition Name="bids-CL2-G0" Address="239.255.1.9"/>
        <NetworkPartition Name="bids-CL2-G1" Address="239.255.1.10"/>
        <NetworkPartition Name="bids-CL2-G2" Address="239.255.1.11"/>
        <NetworkPartition Name="bids-CL2-G3" Address="239.255.1.12"/>
        <NetworkPartition Name="bids-CL3-G0" Address="239.255.1.13"/>
        <NetworkPartition Name="bids-CL3-G1" Address="239.255.1.14"/>
        <NetworkPartition Name="bids-CL3-G2" Address="239.255.1.15"/>
        <NetworkPartition Name="bids-CL3-G3" Address="239.255.1.16"/>
        <NetworkPartition Name="class-CL0" Address="239.255.2.1"/>
        <NetworkPartition Name="class-CL1" Address="239.255.2.2"/>
        <NetworkPartition Name="class-CL2" Address="239.255.2.3"/>
        <NetworkPartition Name="class-CL3" Address="239.255.2.4"/>
      </NetworkPartitions>
      <PartitionMappings>
        <PartitionMapping NetworkPartition="bids-CL0-G0" DCPSPartitionTopic="auctioneers/CL0/G0.*"/>
        <PartitionMapping NetworkPartition="bids-CL0-G1" DCPSPartitionTopic="auctioneers/CL0/G1.*"/>
        <PartitionMapping NetworkPartition="bids-CL0-G2" DCPSPartitionTopic="auctioneers/CL0/G2.*"/>
        <PartitionMapping NetworkPartition="bids-CL0-G3" DCPSPartitionTopic="auctioneers/CL0/G3.*"/>
        <PartitionMapping NetworkPartition="bids-CL1-G0" DCPSPartitionTopic="auctioneers/CL1/G0.*"/>
        <PartitionMapping NetworkPartition="bids-CL1-G1" DCPSPartitionTopic="auctioneers/CL1/G1.*"/>
        <PartitionMapping NetworkPartition="bids-CL1-G2" DCPSPartitionTopic="auctioneers/CL1/G2.*"/>
        <PartitionMapping NetworkPartition="bids-CL1-G3" DCPSPartitionTopic="auctioneers/CL1/G3.*"/>
        <PartitionMapping NetworkPartition="bids-CL2-G0" DCPSPartitionTopic="auctioneers/CL2/G0.*"/>
        <PartitionMapping NetworkPartition="bids-CL2-G1" DCPSPartitionTopic="auctioneers/CL2/G1.*"/>
        <PartitionMapping NetworkPartition="bids-CL2-G2" DCPSPartitionTopic="auctioneers/CL2/G2.*"/>
        <PartitionMapping NetworkPartition="bids-CL2-G3" DCPSPartitionTopic="auctioneers/CL2/G3.*"/>
        <PartitionMapping NetworkPartition="bids-CL3-G0" DCPSPartitionTopic="auctioneers/CL3/G0.*"/>
        <PartitionMapping NetworkPartition="bids-CL3-G1" DCPSPartitionTopic="auctioneers/CL3/G1.*"/>
        <PartitionMapping NetworkPartition="bids-CL3-G2" DCPSPartitionTopic="auctioneers/CL3/G2.*"/>
        <PartitionMapping NetworkPartition="bids-CL3-G3" DCPSPartitionTopic="auctioneers/CL3/G3.*"/>
        <PartitionMapping NetworkPartition="class-CL0" DCPSPartitionTopic="auctioneers/CL0.*"/>
        <PartitionMapping NetworkPartition="class-CL1" DCPSPartitionTopic="auctioneers/CL1.*"/>
        <PartitionMapping NetworkPartition="class-CL2" DCPSPartitionTopic="auctioneers/CL2.*"/>
        <PartitionMapping NetworkPartition="class-CL3" DCPSPartitionTopic="auctioneers/CL3.*"/>
      </PartitionMappings>
    </Partitioning>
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
