# The lumped uncertainty: the generalized force that the nominal model misses (parameter
# errors plus wind), expressed in base_link (FLU, REP 103) at the centre of volume.
std_msgs/Header header          # frame_id: base_link
geometry_msgs/Wrench wrench     # force N, torque N m
float64[36] covariance          # row-major 6x6 of [fx fy fz tx ty tz], FLU; zeros for the truth
