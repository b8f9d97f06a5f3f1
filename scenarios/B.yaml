# Initial condition B of Table 5 (psi = pi/2), recovery point F at the origin.
#   homing-sitl --spawn-controller --scenario scenarios/B.yaml
schema: homing-sitl-scenario/1
name: B
description: initial condition B of Table 5
x0: [-60.0, -55.0, 1.5707963267948966]
target: [0.0, 0.0]
duration: 1600
lambda: 0.5
