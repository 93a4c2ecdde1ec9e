<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profiles of every ROS process of the UAV guidance stack on loopback discovery
  (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, the default): uav_common.ros_env sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless the caller set one
  (fastdds_profiles_any.xml, the service profile alone, for the other discovery ranges).

  1. Loopback transport. With LOCALHOST, rmw_fastrtps (participant.cpp) turns Fast DDS's
  built-in transports off, clears the multicast locators, makes 127.0.0.1 the only initial peer
  and appends a shared-memory transport and a UDPv4 transport of its own, with no interface
  restriction: every listening socket (discovery and user traffic) was bound to 0.0.0.0, so
  reachable from the network. The default participant profile below adds a UDPv4 transport
  restricted to 127.0.0.1 (interfaceWhiteList), and the listening sockets are then bound to
  127.0.0.1 only. What stays on other addresses are the send sockets of rmw's own UDPv4
  transport (one on 0.0.0.0 and one per other IPv4 interface, ephemeral ports); a profile
  cannot remove that transport, and nothing is sent through them (the only peer is
  127.0.0.1, no multicast). tests/ros/test_loopback_sockets.py checks both.

  2. Service replies.
  rmw_fastrtps sends a service response only once the client's reply reader has matched the
  server's reply writer, waiting for it at most the reply writer's max_blocking_time, 100 ms by
  default; right after discovery, on a loaded machine, that is too short and the response is
  dropped ("failed to send response (timeout): client will not receive response";
  ros2/rmw_fastrtps#467, #704). The profile named "service" raises that wait for every service
  of our nodes (their parameter services above all) to 1 s.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uav_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uav_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>uav_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <publisher profile_name="service">
      <qos>
        <reliability>
          <max_blocking_time>
            <sec>1</sec>
          </max_blocking_time>
        </reliability>
      </qos>
    </publisher>
  </profiles>
</dds>
