# Point A under the stronger constant current of Section 4.4.2: 0.9 v_f = 5.96 cm/s along -Y.
# The law knows nothing of the current; in the 3-DOF model it does not reach 3 m within
# 1600 s (REPRODUCTION.md, "What the paper leaves open").
schema: homing-sitl-scenario/1
name: A-current
description: Table 5 point A with the current v_c2 = 0.9 v_f of Section 4.4.2
x0: A
current: [0.0, -0.0596]
duration: 1600
reach_radius: 3.0
lambda: 0.5
