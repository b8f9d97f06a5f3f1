# chi_0w on a 46 kJ battery with the battery-aware choice (FTC_LAMBDA = -1) and hold mode:
# it reaches the 3 m arrival radius and still has energy at T_f = 1600 s, where a fixed
# lambda = 0.05 runs the battery out (scenarios/chi0w-46kJ.yaml).
schema: homing-sitl-scenario/1
name: chi0w-46kJ-auto
description: chi_0w on a 46 kJ battery, lambda chosen by the controller's battery policy, hold at 3 m / 6 m
x0: chi0w
lambda: auto
battery_energy: 46000
reach_radius: 3.0
hold_release: 6.0
