# chi_0w with only 46 kJ of usable energy: less than the 48.8 kJ that lambda = 0.05
# needs over 1600 s, more than the 44.3 kJ of lambda = 0.95 (Table 4). With a fixed
# lambda = 0.05 the battery runs out before T_f; the battery-aware policy is the cure.
schema: homing-sitl-scenario/1
name: chi0w-46kJ
description: chi_0w on a 46 kJ battery
x0: chi0w
lambda: 0.05
battery_energy: 46000
