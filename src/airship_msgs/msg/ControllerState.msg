# The sliding mode controller at one step. Vectors are per degree of freedom
# [x, y, z, roll, pitch, yaw] in the REP 103 convention (ENU position in odom, FLU attitude).
std_msgs/Header header
string controller               # smc or usmc
float64[6] sliding_surface      # s = e_dot + Lambda e, m/s and rad/s
float64[6] tracking_error       # e = pose - desired pose, m and rad
float64[6] desired_pose         # x, y, z (m, odom ENU), roll, pitch, yaw (rad) the law tracks
bool[6] saturated               # thrust, tilt, elevator_left, elevator_right, rudder, tail_thrust at a limit
