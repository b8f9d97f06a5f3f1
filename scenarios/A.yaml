# Initial condition A of Table 5 (psi = pi/2), recovery point F at the origin.
#   homing-sitl --spawn-controller --scenario scenarios/A.yaml
schema: homing-sitl-scenario/1
name: A
description: initial condition A of Table 5
x0: [-86.0, -19.0, 1.5707963267948966]
target: [0.0, 0.0]
duration: 1600
lambda: 0.5
