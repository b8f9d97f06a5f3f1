# Fourier-series coefficients of the homing law (23)-(26), N = 5, designed by
# homing-design --lambda 0.05,0.5,0.95 --no-chain --start reference --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --max-evals 14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_cold_strict.yaml --name designed-cmaes-n5-cold-strict --checkpoint /tmp/homing-design-runs/strict.ckpt --report /tmp/homing-design-runs/strict.json
# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.
schema: homing-coefficients/1
name: designed-cmaes-n5-cold-strict
provenance:
  source: 'homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of Omega (Sections 2.2 and 4.1;
    REPRODUCTION.md for the cost)'
  optimiser: CMA-ES (cma 4.6.0, popsize 11)
  cost: max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) over i = 0..n
  constraint: within 3 m of the point by t = 1400 s and within 3 m at T_f = 1600 s, from every sampled start; |theta_k| <=
    120
  sample: {size: 100, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0,
      0, 0] about the target'}
  command: homing-design --lambda 0.05,0.5,0.95 --no-chain --start reference --samples 100 --seed 1 --compare coeffs/table_b8.yaml
    --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --max-evals
    14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_cold_strict.yaml --name designed-cmaes-n5-cold-strict --checkpoint
    /tmp/homing-design-runs/strict.ckpt --report /tmp/homing-design-runs/strict.json
  date: '2026-12-13T06:37:51+00:00'
series_order: 5
angle_convention: bearing_from_recovery_point
saturation: {lower: -60.0, upper: 60.0}
scenario:
  failed_side: starboard
  dt_s: 0.1
  horizon_s: 1600.0
  initial_radius_m: 100.0
  target: [0.0, 0.0]
  current_mps: [0.0, 0.0]
  integrator: euler
  arrival_radius_m: 3.0
  latest_arrival_s: 1400.0
  final_radius_m: 3.0
  max_coefficient: 120.0
rows:
- lambda: 0.05
  theta: [119.99789045728008, 26.020125932262278, -31.721868528171186, -27.60244339206468, 7.148370157928308, 4.476637071451117,
    18.847109594907558, 12.00328637690598, -8.93334201709169, -2.128817364181231, -9.14464172786021]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.704678
    mean_j_tot_std: 0.213005
    evaluations: 13982
    generations: 1271
    wall_s: 589.8
    stop: time-budget
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T06:37:51+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: 1400.0
      final_radius_m: 3.0
      max_coefficient: 120.0
- lambda: 0.5
  theta: [117.09377751813447, 47.144879220846306, 2.7163621005428458, 1.1708006389839474, 25.502575502146655, -2.9573934498762933,
    25.786089845223874, -12.473721743682423, 4.512084410807196, -12.323524801397053, -2.28028973655614]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.782735
    mean_j_tot_std: 0.503686
    evaluations: 13993
    generations: 1272
    wall_s: 555.3
    stop: max-evals
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T06:37:51+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: 1400.0
      final_radius_m: 3.0
      max_coefficient: 120.0
- lambda: 0.95
  theta: [63.82067226503408, 25.416238485214826, -6.584135559151396, -0.8509488644900686, -2.0626978397452387, -3.1935668943646043,
    2.909318155031512, -0.53428163470522, -0.1671029408500033, -0.27219775231742566, -2.009390250203]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.810136
    mean_j_tot_std: 0.770644
    evaluations: 13993
    generations: 1272
    wall_s: 499.5
    stop: max-evals
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T06:37:51+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: 1400.0
      final_radius_m: 3.0
      max_coefficient: 120.0
