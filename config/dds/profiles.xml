<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profiles for every Vantage process (loaded by vantage::dds::Participant from
  $VANTAGE_DDS_PROFILES or, by default, this file in the source tree).

  Participants (choose with $VANTAGE_DDS_PARTICIPANT, default "vantage.local"):
    vantage.local   shared memory (32 MB segment) for processes on this host, UDPv4 as fallback
    vantage.shm     shared memory only (one host, no network at all). Not recommended: with Fast DDS
                    2.9.1 on a loaded 2-core host it lost samples and stalled reliable writers within
                    a few hundred 256 KB round trips, which vantage.local (same data path, UDP also
                    present) never did; see docs/architecture.md.
    vantage.udp     UDPv4 only, 4 MB socket buffers: several hosts, or as a latency reference
    vantage.loopback  UDPv4 on 127.0.0.1 only, unicast discovery: another DDS kept to loopback (tests/cyclone)
  Several hosts with a discovery server: vantage.udp plus ROS_DISCOVERY_SERVER=<ip>:<port> (Fast DDS
  turns SIMPLE participants into clients of that server), see docs/architecture.md.
  DDS Security participants (and any with VANTAGE_DDS_PEERS / VANTAGE_DDS_ADDRESS) discover by
  unicast instead, their discovery on one UDP port: common/dds/src/participant.cpp, docs/security.md.

  Endpoint QoS by role: "<role>.writer" / "<role>.reader"; the topic -> role table is
  common/dds/include/vantage/dds/topics.hpp. Large or unbounded types use the realloc memory policy
  and few preallocated samples (a RangeImage's max size is ~0.5 MB). Writers send heartbeats every
  50 ms (Fast DDS default: 3 s): a reliable history is freed only by acknowledgements, which readers
  send in reply to heartbeats; with the default a burst of range images on shared memory filled the
  KEEP_ALL history and blocked the writer.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>vantage_shm</transport_id>
        <type>SHM</type>
        <!-- a full 256x256 range image is 262 KB; 32 MB holds many in flight plus map deltas -->
        <segment_size>33554432</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>vantage_udp</transport_id>
        <type>UDPv4</type>
        <!-- without large socket buffers a 256 KB sample's fragments overflow them and are repaired -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>vantage_loopback</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- the initial peer 127.0.0.1 is asked at the ports of participant ids 0..31 (default 0..3:
             a run has about ten participants, which would not all find each other) -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="vantage.local" is_default_profile="true">
      <rtps>
        <name>vantage</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vantage_shm</transport_id>
          <transport_id>vantage_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="vantage.shm">
      <rtps>
        <name>vantage</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vantage_shm</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- UDPv4 on 127.0.0.1 alone, discovery by unicast to 127.0.0.1: to meet another DDS on this
         host that is kept to loopback (tests/cyclone: Cyclone DDS), which cannot reach the host
         addresses vantage.udp announces. Nothing is sent off the host. -->
    <participant profile_name="vantage.loopback">
      <rtps>
        <name>vantage</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vantage_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>

    <participant profile_name="vantage.udp">
      <rtps>
        <name>vantage</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vantage_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- sensor_data: range images. Reliable and KEEP_ALL: no scan is ever dropped; a writer blocks
         (up to 2 s) rather than overwrite one a reader has not acknowledged. -->
    <data_writer profile_name="sensor_data.writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>32</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_data.reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>32</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- map_snapshot: the latest map, durable so a late or restarted replica gets it at once. -->
    <data_writer profile_name="map_snapshot.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><allocated_samples>1</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="map_snapshot.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><allocated_samples>1</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>

    <!-- map_delta: every delta matters (a lost one is a version gap); the last 32 stay available
         to late joiners, who load the snapshot first and then the deltas after it. -->
    <data_writer profile_name="map_delta.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><allocated_samples>4</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="map_delta.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><allocated_samples>4</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>

    <!-- event: results that must all arrive (registered scans, model updates, replies, motion
         results). Volatile: a reply is only meaningful to the requester that is running. -->
    <data_writer profile_name="event.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos><allocated_samples>4</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="event.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos><allocated_samples>4</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- command: requests (scan, view plan, motion plan, trajectory). Volatile on purpose: a
         restarted server must not re-execute an old trajectory. Requesters wait for a match and
         retry on timeout, with the same request_id. -->
    <data_writer profile_name="command.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><allocated_samples>2</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos><allocated_samples>2</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- state: joint states, a stream where only the latest matters; reliable so recordings are
         complete, shallow so a slow reader never stalls the arm. -->
    <data_writer profile_name="state.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- status: heartbeats. Liveliness AUTOMATIC: the writer's participant asserts it every
         second; a reader sees the service as gone after 3 s without it. The latest status is
         durable for monitors that start late. -->
    <data_writer profile_name="status.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec></lease_duration>
          <announcement_period><sec>1</sec></announcement_period>
        </liveliness>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="status.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec></lease_duration>
        </liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
