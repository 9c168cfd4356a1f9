# Malformed on purpose: infinite process noise.
# expect: process_std_velocity_m_s
# ROS 2 parameters of the lumped-uncertainty observer (UKF) node and of the in-process loop.
observer:
  ros__parameters:
    alpha: 1.0                 # with kappa 0 every sigma weight is >= 0: P stays PD by construction
                               # (alpha 0.1 gives a centre weight of -96, 1e-3 one near -1e6)
    beta: 2.0
    kappa: 0.0
    nominal_step_s: 0.002      # process noise below is per step of this length
    initial_std_position_m: 0.1
    initial_std_attitude_rad: 0.01
    initial_std_velocity_m_s: 0.05
    initial_std_rate_rad_s: 0.01
    initial_std_force_N: 2.0   # about 15 % of the largest force
    initial_std_moment_N_m: 2.0
    process_std_position_m: 1.0e-5   # kinematics are exact
    process_std_attitude_rad: 1.0e-5
    process_std_velocity_m_s: .inf  # dynamics: moderate; smaller lets d absorb the mismatch
    process_std_rate_rad_s: 1.0e-4
    # d: 0.0025 N^2 per step. The spec's rule of thumb (0.05 N^2: a 5 N jump in about 1 s) makes
    # d_hat jitter from step to step and the USMC chatter more than the SMC; at this value the
    # paper's windows are still followed within their 2 s settling (RMS error <= 11 % of peak).
    process_std_force_N: 0.05
    process_std_moment_N_m: 0.05
    measurement_std: [0.05, 0.0035, 0.02, 0.0035]  # position m, attitude rad, velocity m/s, rate rad/s
