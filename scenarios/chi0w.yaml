# The paper's worst initial condition chi_0w (Section 4.1), the set-up of Tables 3 and 4:
# Euler, dT = 0.1 s, T_f = 1600 s, recovery point at the origin, starboard thruster failed.
#   homing-sitl --spawn-controller --scenario scenarios/chi0w.yaml
schema: homing-sitl-scenario/1
name: chi0w
description: worst initial condition of Section 4.1 (Table 4 row for lambda = 0.05)
x0: [70.26, 70.26, 5.14, 0.0, 0.0, 0.0]
target: [0.0, 0.0]
duration: 1600
dt: 0.1
failed_side: starboard
integrator: euler
reach_radius: 1.5
lambda: 0.05
