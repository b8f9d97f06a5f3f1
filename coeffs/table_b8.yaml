# Fourier-series coefficients of the homing law (23)-(26), N = 5.
# Transcribed from Table B.8 of the paper (../shared/paper/energy-efficient-ftc-homing.md).
# theta = [b0, b1, c1, b2, c2, b3, c3, b4, c4, b5, c5]; h(alpha) = b0/2 + sum_j (b_j cos(j alpha) + c_j sin(j alpha)).
schema: homing-coefficients/1
name: paper-table-b8
provenance:
  source: "An energy efficient fault-tolerant controller for homing of underactuated AUVs (paper in shared/paper/)"
  table: "B.8"
  method: "min-max over 100 Monte Carlo initial conditions, genetic algorithm with elitism (Section 4.1)"
  notes: "Rows for lambda 0.90 and 0.95 are identical in the paper; kept as printed."
series_order: 5
# alpha = psi - atan2(y - y_r, x - x_r): bearing from the recovery point to the vehicle (REPRODUCTION.md §1).
angle_convention: bearing_from_recovery_point
saturation: {lower: -60.0, upper: 60.0}
# Optimised with the starboard thruster failed; a failed port thruster uses h(-alpha).
scenario: {failed_side: starboard, dt_s: 0.1, horizon_s: 1600.0, initial_radius_m: 100.0, target: [0.0, 0.0]}
rows:
  - lambda: 0.05
    theta: [100.53, 29.09, -12.70, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14]
  - lambda: 0.10
    theta: [100.53, 29.09, -14.05, -8.55, 4.05, 3.68, 6.25, 3.48, -7.45, -2.62, -4.40]
  - lambda: 0.15
    theta: [100.53, 29.09, -14.32, -8.63, 4.05, 3.68, 6.82, 3.48, -6.56, -2.62, -3.85]
  - lambda: 0.20
    theta: [101.33, 27.42, -14.66, -12.57, 7.64, -0.39, 12.04, 1.68, -4.73, -3.43, -4.20]
  - lambda: 0.25
    theta: [101.33, 27.42, -14.66, -12.57, 7.64, -0.39, 12.04, -0.32, -5.07, -3.43, -5.75]
  - lambda: 0.30
    theta: [99.46, 29.25, -14.95, -9.13, 5.04, 2.62, 9.49, 3.48, -6.56, -2.11, -5.68]
  - lambda: 0.35
    theta: [99.46, 29.25, -15.78, -9.32, 4.36, 2.62, 9.49, 3.48, -6.56, -2.44, -6.43]
  - lambda: 0.40
    theta: [98.85, 29.25, -15.30, -9.06, 5.04, 1.89, 10.40, 2.21, -6.68, -2.91, -6.78]
  - lambda: 0.45
    theta: [99.46, 29.25, -17.96, -9.39, 4.47, 2.62, 11.37, 2.63, -6.68, -2.91, -6.78]
  - lambda: 0.50
    theta: [99.46, 29.25, -17.99, -9.78, 5.04, 2.62, 11.68, 2.10, -6.68, -3.43, -7.63]
  - lambda: 0.55
    theta: [98.29, 29.25, -18.33, -10.21, 3.45, 1.79, 11.44, 2.31, -6.68, -3.06, -8.27]
  - lambda: 0.60
    theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 12.74, 2.40, -6.68, -3.43, -8.87]
  - lambda: 0.65
    theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 12.75, 2.31, -6.68, -3.43, -8.87]
  - lambda: 0.70
    theta: [97.36, 29.25, -17.99, -10.21, 4.22, 1.79, 14.25, 2.40, -5.40, -3.43, -9.09]
  - lambda: 0.75
    theta: [95.95, 29.25, -17.99, -10.21, 7.20, 1.79, 14.84, 2.40, -5.40, -3.43, -7.34]
  - lambda: 0.80
    theta: [95.95, 29.25, -17.99, -11.95, 7.20, 1.79, 15.89, 2.82, -5.40, -3.43, -8.34]
  - lambda: 0.85
    theta: [95.95, 29.25, -17.99, -11.95, 7.20, 1.79, 15.84, 2.53, -5.40, -3.43, -8.27]
  - lambda: 0.90
    theta: [94.75, 29.25, -17.99, -13.89, 7.20, 0.99, 16.53, 2.53, -4.73, -5.39, -8.87]
  - lambda: 0.95
    theta: [94.75, 29.25, -17.99, -13.89, 7.20, 0.99, 16.53, 2.53, -4.73, -5.39, -8.87]
