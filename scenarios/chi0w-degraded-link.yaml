# chi_0w with a degraded navigation and link, for the reliability work:
# 0.3 m position noise, a 20 s navigation dropout at t = 300 s, 5 % loss each way,
# 0.2 s one-way delay. Deterministic for a given seed.
schema: homing-sitl-scenario/1
name: chi0w-degraded-link
description: chi_0w with navigation noise, a dropout, packet loss and delay
x0: chi0w
lambda: 0.5
nav_noise: 0.3
nav_dropout: [300, 20]
loss_up: 0.05
loss_down: 0.05
delay: 0.2
command_timeout: 0.5
seed: 1
