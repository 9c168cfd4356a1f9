# The six actuators of the airship, commanded or applied. The signs are the vehicle's own
# (defined in the body frame FRD of the model): they do not change with REP 103 frames.
std_msgs/Header header    # stamp: the odometry stamp this answers (sim or telemetry time)
float64 thrust            # total main thrust of the gondola thrusters, N, >= 0
float64 tilt              # thrust tilt about the body's lateral axis, rad, > 0 tilts the thrust up
float64 elevator_left     # rad, > 0 trailing edge down
float64 elevator_right    # rad, > 0 trailing edge down
float64 rudder            # rad, > 0 trailing edge to port (yaws the nose to port)
float64 tail_thrust       # tail rotor thrust, N, > 0 towards starboard (yaws the nose to port)
