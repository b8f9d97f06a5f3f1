# Fourier-series coefficients of the homing law (23)-(26), N = 5.
# Transcribed from Table B.8 of the paper (../shared/paper/energy-efficient-ftc-homing.md).
# theta = [b0, b1, c1, b2, c2, b3, c3, b4, c4, b5, c5]; h(alpha) = b0/2 + sum_j (b_j cos(j alpha) + c_j sin(j alpha)).
schema: homing-coefficients/1
name: paper-table-b8
provenance: {source: An energy efficient fault-tolerant controller for homing of underactuated AUVs (paper in shared/paper/),
  table: B.8, method: 'min-max over 100 Monte Carlo initial conditions, genetic algorithm with elitism (Section 4.1)', notes: Rows
    for lambda 0.90 and 0.95 are identical in the paper; kept as printed.}
series_order: 5
angle_convention: bearing_from_recovery_point
saturation: {lower: -60.0, upper: 60.0}
scenario:
  failed_side: starboard
  dt_s: 0.1
  horizon_s: 1600.0
  initial_radius_m: 100.0
  target: [0.0, 0.0]
rows:
- lambda: 0.05
  theta: [100.53, 29.09, -12.7, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 260.1, 532.2, 1081.7, 1639.1]
    homing_power_w: 30.4977
    wait_power_w: 30.3418
    hold_power_w: 26.1906
- lambda: 0.1
  theta: [100.53, 29.09, -14.05, -8.55, 4.05, 3.68, 6.25, 3.48, -7.45, -2.62, -4.4]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.1, 538.6, 1088.5, 1637.8]
    homing_power_w: 30.3643
    wait_power_w: 29.429
    hold_power_w: 26.1868
- lambda: 0.15
  theta: [100.53, 29.09, -14.32, -8.63, 4.05, 3.68, 6.82, 3.48, -6.56, -2.62, -3.85]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 264.2, 541.0, 1093.3, 1645.0]
    homing_power_w: 30.3223
    wait_power_w: 29.4665
    hold_power_w: 26.191
- lambda: 0.2
  theta: [101.33, 27.42, -14.66, -12.57, 7.64, -0.39, 12.04, 1.68, -4.73, -3.43, -4.2]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 259.9, 530.6, 1093.0, 1638.7]
    homing_power_w: 30.4847
    wait_power_w: 28.6655
    hold_power_w: 26.1913
- lambda: 0.25
  theta: [101.33, 27.42, -14.66, -12.57, 7.64, -0.39, 12.04, -0.32, -5.07, -3.43, -5.75]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.9, 539.9, 1090.6, 1640.8]
    homing_power_w: 30.3402
    wait_power_w: 28.0874
    hold_power_w: 26.1906
- lambda: 0.3
  theta: [99.46, 29.25, -14.95, -9.13, 5.04, 2.62, 9.49, 3.48, -6.56, -2.11, -5.68]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 258.3, 539.1, 1090.3, 1647.6]
    homing_power_w: 29.9851
    wait_power_w: 28.3033
    hold_power_w: 26.0
- lambda: 0.35
  theta: [99.46, 29.25, -15.78, -9.32, 4.36, 2.62, 9.49, 3.48, -6.56, -2.44, -6.43]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 259.6, 542.6, 1096.6, 1650.0]
    homing_power_w: 29.9271
    wait_power_w: 28.1307
    hold_power_w: 26.1874
- lambda: 0.4
  theta: [98.85, 29.25, -15.3, -9.06, 5.04, 1.89, 10.4, 2.21, -6.68, -2.91, -6.78]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 261.6, 546.3, 1104.3, 1661.2]
    homing_power_w: 29.876
    wait_power_w: 27.7371
    hold_power_w: 26.1798
- lambda: 0.45
  theta: [99.46, 29.25, -17.96, -9.39, 4.47, 2.62, 11.37, 2.63, -6.68, -2.91, -6.78]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 260.6, 541.7, 1104.2, 1657.0]
    homing_power_w: 29.7118
    wait_power_w: 27.4347
    hold_power_w: 26.1821
- lambda: 0.5
  theta: [99.46, 29.25, -17.99, -9.78, 5.04, 2.62, 11.68, 2.1, -6.68, -3.43, -7.63]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 266.3, 545.9, 1103.2, 1665.4]
    homing_power_w: 29.5817
    wait_power_w: 27.3017
    hold_power_w: 26.1814
- lambda: 0.55
  theta: [98.29, 29.25, -18.33, -10.21, 3.45, 1.79, 11.44, 2.31, -6.68, -3.06, -8.27]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 273.1, 542.2, 1114.5, 1678.7]
    homing_power_w: 29.3966
    wait_power_w: 27.2254
    hold_power_w: 26.0
- lambda: 0.6
  theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 12.74, 2.4, -6.68, -3.43, -8.87]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.0, 551.9, 1124.8, 1689.1]
    homing_power_w: 29.2001
    wait_power_w: 27.0477
    hold_power_w: 26.1796
- lambda: 0.65
  theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 12.75, 2.31, -6.68, -3.43, -8.87]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.4, 552.5, 1126.4, 1691.2]
    homing_power_w: 29.1961
    wait_power_w: 27.0399
    hold_power_w: 26.0
- lambda: 0.7
  theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 14.25, 2.4, -5.4, -3.43, -9.09]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.8, 553.5, 1127.4, 1693.4]
    homing_power_w: 29.1827
    wait_power_w: 26.9319
    hold_power_w: 26.0
- lambda: 0.75
  theta: [95.95, 29.25, -17.99, -10.21, 7.2, 1.79, 14.84, 2.4, -5.4, -3.43, -7.34]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 274.4, 563.3, 1147.0, 1742.1]
    homing_power_w: 28.8246
    wait_power_w: 26.8918
    hold_power_w: 26.1767
- lambda: 0.8
  theta: [95.95, 29.25, -17.99, -11.95, 7.2, 1.79, 15.89, 2.82, -5.4, -3.43, -8.34]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 293.4, 586.0, 1179.6, 1793.9]
    homing_power_w: 28.4532
    wait_power_w: 26.923
    hold_power_w: 26.177
- lambda: 0.85
  theta: [95.95, 29.25, -17.99, -11.95, 7.2, 1.79, 15.84, 2.53, -5.4, -3.43, -8.27]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 295.6, 590.5, 1186.9, 1784.0]
    homing_power_w: 28.4369
    wait_power_w: 26.9123
    hold_power_w: 26.0
- lambda: 0.9
  theta: [94.75, 29.25, -17.99, -13.89, 7.2, 0.99, 16.53, 2.53, -4.73, -5.39, -8.87]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 306.6, 638.6, 1281.5, 1935.2]
    homing_power_w: 27.8497
    wait_power_w: 26.9387
    hold_power_w: 26.1748
- lambda: 0.95
  theta: [94.75, 29.25, -17.99, -13.89, 7.2, 0.99, 16.53, 2.53, -4.73, -5.39, -8.87]
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 306.6, 638.6, 1281.5, 1935.2]
    homing_power_w: 27.8497
    wait_power_w: 26.9387
    hold_power_w: 26.1748
predictions: {method: 'sim_bridge.predictions: MEDUSA 3-DOF model, Euler dT 0.1 s, 8 initial headings per distance (worst
    case), mean powers over the homing runs and a 600 s waiting window', arrival_radius_m: 3.0, release_radius_m: 6.0, computed: '2026-12-13',
  command: python -m sim_bridge.predictions coeffs/table_b8.yaml}
