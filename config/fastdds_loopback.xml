<?xml version="1.0" encoding="UTF-8" ?>
<!--
  pndmp's Fast DDS profile for tests and demos: DDS stays on this machine.

  One UDPv4 transport bound to 127.0.0.1 replaces the builtin transports (no shared-memory
  transport, no other interface), and discovery goes to unicast peers on 127.0.0.1 (no
  multicast peer). The project sets FASTRTPS_DEFAULT_PROFILES_FILE to this file, with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own, wherever it starts
  ROS itself (make test, pndmp demo ros, bench/ros_plan.py); a user's own launch keeps the
  user's DDS settings. See docs/ros-interfaces.md, "DDS on loopback".
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>pndmp_udpv4_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- discovery tries this many participant ports on each initial peer (default 4) -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="pndmp_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>pndmp_udpv4_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- participants on this host are found by unicast on 127.0.0.1 (32 per domain;
               a test starts about six) -->
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
