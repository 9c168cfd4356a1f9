<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of every process of the graph (set by the runner through
     FASTRTPS_DEFAULT_PROFILES_FILE; the QoS themselves come from the contract). Reliable
     writers send a heartbeat every 50 ms instead of every 3 s, so that a node that stops waits
     at most that long for the acknowledgement of its last messages (the recorder's above all).
     The participant's flow-controller thread (dds.asyn: resends, late joiners) runs on the
     default scheduler whatever the node's priority: it spins while a writer's lock is held,
     and at SCHED_FIFO on the core of the thread that holds it, that thread never runs again. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="airship_sil_participant" is_default_profile="true">
    <rtps>
      <builtin_controllers_sender_thread>
        <scheduling_policy>0</scheduling_policy>
      </builtin_controllers_sender_thread>
    </rtps>
  </participant>
  <data_writer profile_name="airship_sil_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
