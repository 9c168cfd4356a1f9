# ROS 2 parameters of the controller node (and of the in-process loop). Vectors are per DOF
# [x, y, z, phi, theta, psi] in SI units, or per virtual input [Fx, Fz, de, da, dr, Tt].
# One set of gains for the vehicle: SMC and USMC use the same ones (the paper's comparison).
controller:
  ros__parameters:
    kind: usmc                                     # smc | usmc
    switching: sat                                 # sign | sat | tanh
    surface_slope: [0.4, 0.4, 0.4, 1.0, 1.0, 1.0]  # Lambda, 1/s
    switching_gain: [0.5, 0.5, 0.5, 1.0, 1.0, 1.0] # K, m/s^2 and rad/s^2
    boundary_layer: [1.0, 1.0, 1.0, 1.0, 1.0, 0.3] # Phi, m/s and rad/s; thin on yaw: a weak rudder still closes the heading loop
    cross_track_lookahead_m: 15.0
    tau_weights: [1.0, 0.01, 1.0, 1.0, 1.0, 1.0]   # low on Y: no pure side force can be made
    axis_priority: [1, 1, 1, 2, 2, 1]              # roll and pitch get what X, Y, Z, N leave
    input_weights: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # regularisation on v / half range
    aileron_share: 0.3333333333333333              # differential share of the elevator travel
    max_crab_deg: 30.0                             # limit of the USMC's sideslip feedforward
    # USMC: low-pass time constants on d_hat per DOF, s. Yaw's was 0.05 while the priorities'
    # second pass could trade the tail rotor for roll (a weak rudder's loop cycled at 0.3).
    estimate_filter_s: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    # The thrust tilt follows the allocated one with a lag of this / T^2 (s; T in N): 0.29 s at
    # the trim thrust (3.7 N), an eighth of the heave loop's 1 / Lambda; 4 ms at full thrust.
    tilt_lag_s_N2: 4.0
