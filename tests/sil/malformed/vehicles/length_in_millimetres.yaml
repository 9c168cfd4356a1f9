# Malformed on purpose: the hull length in millimetres.
# expect: L = 4700
# Default airship: PX4 cloudship hull and masses, enlarged fins, added control surfaces.
# Frames: body FRD with its origin at the centre of volume (CV); earth NED. SI units unless a
# key says otherwise (`_deg`).
#
# Checked against a separate implementation of the same equations (see model.md): trim at
# 2.3 / 5.0 / 5.5 m/s needs 0.78 / 3.73 / 4.52 N with elevator -9.3 / +6.1 / +5.7 deg; a 10 deg
# rudder step at 5 m/s turns with a 31.6 m radius; hover pendulum periods 2.0 s (roll) and
# 3.9 s (pitch); all modes stable at 5 m/s.
name: default

# Environment
rho: 1.225          # air density, kg/m^3 (ISA sea level)
g: 9.81             # gravity, m/s^2

# Hull: prolate ellipsoid, fineness ratio L/D = 2.94
L: 4700              # length, m
D: 1.6              # maximum diameter, m
V: 5.97             # envelope volume, m^3 (pi/6 L D^2 = 6.30 for the ideal ellipsoid; 5.97 measured)
x_cv_from_nose: 2.22  # CV position behind the nose, m

# Masses. Neutral buoyancy: B = W = m g = 7.3133 * 9.81.
m: 7.3133           # total mass including the gas, kg
B: 71.743473        # buoyancy, N (rho g V = 71.742 with the volume above)
r_G: [0.0, 0.0, 0.49538]  # CG from the CV in body FRD, m (az > 0: CG hangs below the CV)

# Rigid-body inertia about the CV, kg m^2 (enters M as [[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]])
Jx: 4.1546
Jy: 8.7996
Jz: 5.7830
Jxz: 0.3311

# Added mass, kg and kg m^2. Lamb's factors for L/D 2.94: k1 = 0.12555 (axial), k2 = 0.79930
# (transverse), k' = 0.45438 (rotational), on the displaced air rho V = 7.3133 kg:
#   a11 = k1 rho V = 0.9182; a22 = a33 = k2 rho V + a_fin = 5.8455 + 0.7964;
#   a55 = a66 = k' I_air (4.0956, I_air = rho V (L^2 + D^2) / 20) plus the fins' share.
a11: 0.91814
a22: 6.6419
a33: 6.6419
a44: 0.58989
a55: 6.4371
a66: 6.4371
# Fin added-mass coupling: M[1,5] = M[5,1] -= a_fin l_fin_am, M[2,4] = M[4,2] += a_fin l_fin_am.
a_fin: 0.79637      # added mass of one fin pair, kg
l_fin_am: 1.815     # arm of the fin added mass behind the CV, m

# Aerodynamic coefficients (Jones-DeLaurier / Gomes form). They include their reference areas
# and lengths, so force = q * C [N] with q in Pa and C in m^2, moment = q * C [N m] with C in m^3.
# Hull (Munk) terms C*1, fin normal-force terms C*2 (fin pair normal-force slope K_f = 4.0 m^2/rad
# at 1.615 m aft of the CV: CY2 = CZ2 = -K_f/2, CM2 = -CN2 = -K_f/2 * 1.615), hull cross-flow C*3,
# control surfaces C*4 (the same slope per radian of deflection, at the same arm), roll CL*.
CX1: -0.24494       # axial drag area of hull, gondola and fins (< 0)
CX2: 0.66879
CY1: -0.66879
CY2: -2.0001
CY3: -1.6623
CY4: 2.0001
CZ1: -0.66879
CZ2: -2.0001
CZ3: -1.6623
CZ4: -2.0001
CL2: 0.051
CL3: 1.6668
CM1: 2.7063         # Munk pitching moment (destabilising, > 0): (a33 - a11 of the hull) / (rho / 2)
CM2: -3.2301
CM3: -2.7954
CM4: -3.2301
CN1: -2.7063        # Munk yawing moment (destabilising, < 0)
CN2: 3.2301
CN3: 2.7954
CN4: -3.2301

# Rate damping: linear fin terms scale with airspeed, quadratic hull terms do not.
Zq_lin: 5.2169      # kg/m: Y += Zq_lin Va r, Z -= Zq_lin Va q (fin lift from the rate at the fins)
Mq_lin: 8.3283      # kg: M -= Mq_lin Va q, N -= Mq_lin Va r
Lp_lin: 3.4032      # kg: L -= Lp_lin Va p
Kqq: 8.9534         # kg m^2: M -= Kqq |q| q, N -= Kqq |r| r (hull cross-flow on rotation)
Kpp: 0.921          # kg m^2: L -= Kpp |p| p

# Propulsion: two gondola thrusters (total thrust T, common tilt mu about body y) and a tail rotor
# in the bottom fin thrusting along +y.
xp: 0.32            # thruster position ahead of the CV, m
yp: 0.45            # lateral offset of each thruster (symmetric pair: no net moment), m
zp: 0.8486          # thruster position below the CV, m
xt: -1.88           # tail rotor position (behind the CV), m
zt: 0.5634          # tail rotor position below the CV, m

# Actuators u = [T, mu, deL, deR, dr, Tt]: limits and first-order lag time constants.
actuators:
  thrust_N:           {min: 0.0,   max: 31.8, time_constant_s: 0.05}   # full static thrust
  tilt_deg:           {min: -90.0, max: 90.0, time_constant_s: 0.20}   # > 0 tilts thrust up
  elevator_left_deg:  {min: -30.0, max: 30.0, time_constant_s: 0.05}   # > 0 trailing edge down
  elevator_right_deg: {min: -30.0, max: 30.0, time_constant_s: 0.05}
  rudder_deg:         {min: -30.0, max: 30.0, time_constant_s: 0.05}   # > 0 trailing edge left
  tail_thrust_N:      {min: -2.35, max: 2.35, time_constant_s: 0.025}  # > 0 along body +y
