# The paper's vehicle: Table 2 exactly, and an ideal thruster (the propeller follows the
# command at once). Every number of the paper is reproduced with it; it is the default.
schema: homing-vehicle/1
name: paper
description: MEDUSA-class AUV of Cerrada et al., Table 2 (3-DOF surface model, Häusler's L-model for the power)
provenance:
  source: "Cerrada, Chaos, Moreno-Salinas, Pascoal, Aranda: energy-efficient fault-tolerant homing of a MEDUSA-class AUV with one thruster, Table 2"
  power_model: "Häusler (2015) L-model, eqs. (27)-(34), with REPRODUCTION.md §2 (P = R_a I^2 + K_e n I, n in rev/s)"
  actuator: "not modelled in the paper: ideal"
dynamics:
  X_u: {value: -0.2, unit: kg/s}
  X_uu: {value: -25.0, unit: kg/m}
  Y_v: {value: -55.1, unit: kg/s}
  Y_vv: {value: -101.3, unit: kg/m}
  N_r: {value: -4.14, unit: kg m^2/s}
  N_rr: {value: -6.23, unit: kg m^2}
  K: {value: 3.6e-3, unit: N}
  L: {value: 0.25, unit: m}
  m_u: {value: 37.0, unit: kg}
  m_v: {value: 47.0, unit: kg}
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
  lag_pole: {value: null, unit: rad/s}
  delay: {value: 0.0, unit: s}
  dead_zone: {value: 0.0, unit: "%"}
  rate_limit: {value: null, unit: "%/s"}
