<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profiles of the UAV guidance stack's ROS processes when discovery is NOT restricted
  to this host (discovery range subnet, off or system_default): uav_common.ros_env sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file then, unless the caller set one. On loopback (the
  default) fastdds_profiles.xml is used instead: the same service profile plus the loopback
  transport.

  rmw_fastrtps sends a service response only once the client's reply reader has matched the
  server's reply writer, waiting for it at most the reply writer's max_blocking_time, 100 ms by
  default; right after discovery, on a loaded machine, that is too short and the response is
  dropped ("failed to send response (timeout): client will not receive response";
  ros2/rmw_fastrtps#467, #704). The profile named "service" raises that wait for every service
  of our nodes (their parameter services above all) to 1 s. Nothing else is changed.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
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
