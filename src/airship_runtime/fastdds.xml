<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of every process of the graph (set by the runner through
     FASTRTPS_DEFAULT_PROFILES_FILE; the QoS themselves come from the contract). Reliable
     writers send a heartbeat every 50 ms instead of every 3 s, so that a node that stops waits
     at most that long for the acknowledgement of its last messages (the recorder's above all). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="airship_sil_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
