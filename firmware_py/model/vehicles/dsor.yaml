# The MEDUSA-class "mred" of DSOR-ISR's open-source simulation (IST Lisbon), ROS1 stack (farol),
# as published in its configuration and code: the values are read off, not fitted to anything.
# Where the simulator has no number (the power model) the paper's Häusler values are kept.
schema: homing-vehicle/1
name: dsor
description: DSOR-ISR MEDUSA (mred) simulation, ROS1 farol stack, horizontal plane (the vehicle of the paper's Section 4.4)
provenance:
  source: "dsor-isr/farol farol_bringup/config/defaults/mred/sim.yaml @ 83ab91afea5768e1bb868ef586956ac293b3d964 (the same values in dsor-isr/medusa_simulation medusa_sim_bringup/config/simulation/mred/sim.yaml @ a47dfbdc7ad33cc4fa3cc315e32a441ec1d4488e and dsor-isr/farol2 farol2_bringup/config/mred/default/sim.yaml @ 78d3730c8ee3d180cb4c61de2f9c511da035071c)"
  model: "dsor-isr/medusa_base medusa_sim/auv_sim/src/algorithms/AUV.cpp @ 07be6b062c08a9fa91e75ba6cfbfb2b44fe0c65e: M = rigid-body mass matrix + added_mass_tensor; D = linear_damping + quadratic_damping * |v| (diagonal); thrust = a x^2 per thruster (lump_param_positive/negative, b = c = 0); x in RPM = command % * gain; dead zone (min_input) then first-order lag y(k+1) = exp(-pole T) y(k) + (1 - exp(-pole T)) u(k - N), N = round(delay / T); no rate limit"
  masses: "m_u = mass 30 + added 20 = 50 kg; m_v = 30 + 30 = 60 kg; m_r = inertia_tensor z 4.14 + added 0.5 = 4.64 kg m^2 (sums ours)"
  damping: "linear_damping_tensor [0.0, -55.1, ..., -4.14]; quadratic_damping_tensor [-27.5, -101.0, ..., -6.23] (surge, sway, yaw)"
  thrust_gain: "K = lump_param_positive 1.77778e-6 N/RPM^2 x gain 45 RPM/% squared = 3.6000045e-3 N/%^2 (ours; max 36 N at 100 %, as control.yaml max_thrust_norm)"
  lever_arm: "allocation_matrix rows [1, 0, 0, -0.25, -0.15, 0] and [1, 0, 0, -0.25, 0.15, 0]: the stern thrusters sit 0.25 m aft and 0.15 m to each side; the yaw moment is l x F, so the arm is the lateral 0.15 m (the paper's L = 0.25 m is the longitudinal offset)"
  thrusters: "sim.yaml thrusters: pole 7.2115 rad/s, delay 0.345 s, min_input 8.6 % (commands below it set to 0, not shifted), max_input 100 %"
  power_model: "not part of the DSOR simulation: the paper's Table 2 (Häusler 2015 L-model), l_y = 0.15 m as the allocation's lateral offset"
  read_by: "a lookup of the stored public repositories, 2026-12-14"
dynamics:
  X_u: {value: 0.0, unit: kg/s}
  X_uu: {value: -27.5, unit: kg/m}
  Y_v: {value: -55.1, unit: kg/s}
  Y_vv: {value: -101.0, unit: kg/m}
  N_r: {value: -4.14, unit: kg m^2/s}
  N_rr: {value: -6.23, unit: kg m^2}
  K: {value: 3.6000045e-3, unit: N}
  L: {value: 0.15, unit: m}
  m_u: {value: 50.0, unit: kg}
  m_v: {value: 60.0, unit: kg}
  m_r: {value: 4.64, unit: kg m^2}
power:
  R_a: {value: 0.66, unit: ohm}
  K_e: {value: 0.259022, unit: V s/rev}
  K_t: {value: 0.259022, unit: N m/A}
  P_hotel: {value: 26.0, unit: W}
  b_friction: {value: 1.0e-6, unit: N m s}
  n_max: {value: 71.6, unit: rev/s}
  rho: {value: 1023.0, unit: kg/m^3}
  d_p: {value: 0.076, unit: m}
  l_y: {value: 0.15, unit: m}
  k1: {value: 0.7, unit: "1"}
  k2: {value: 1.35, unit: "1"}
  C_L_max: {value: 0.5749, unit: "1"}
  C_D_max: {value: 1.0383, unit: "1"}
  C_D_min: {value: 0.0273, unit: "1"}
  o_L: {value: -1.6157, unit: deg}
  o_D: {value: 1.9309, unit: deg}
actuator:
  lag_pole: {value: 7.2115, unit: rad/s}
  delay: {value: 0.345, unit: s}
  dead_zone: {value: 8.6, unit: "%"}
  rate_limit: {value: null, unit: "%/s"}
