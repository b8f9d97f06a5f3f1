# Fourier-series coefficients of the homing law (23)-(26), N = 5, designed by
# homing-design --lambda 0.05,0.5,0.95 --no-chain --start reference --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --validation 1000 --validation-seed 3 --augment 5 --validate-every 20 --max-evals 14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_validated.yaml --name designed-cmaes-n5-validated --checkpoint /tmp/homing-design-runs/validated.ckpt --report /tmp/homing-design-runs/validated.json
# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.
schema: homing-coefficients/1
name: designed-cmaes-n5-validated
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
    --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --validation
    1000 --validation-seed 3 --augment 5 --validate-every 20 --max-evals 14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_validated.yaml
    --name designed-cmaes-n5-validated --checkpoint /tmp/homing-design-runs/validated.ckpt --report /tmp/homing-design-runs/validated.json
  date: '2026-12-13T09:19:33+00:00'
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
  theta: [119.99996522037492, 29.412530950535093, -23.335487698944824, -23.334155006341856, 12.494373918274214, 1.339635286852058,
    16.62692838784992, 5.651775981256343, -13.602963431629794, -4.485539578636221, -11.315147026441643]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 107
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.76145
    mean_j_tot_std: 0.247289
    evaluations: 13993
    generations: 1272
    wall_s: 472.3
    stop: max-evals
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 7
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 517]
      - [0, 275]
      - [20, 793]
      - [37, 555]
      broken_at_end: 0
    date: '2026-12-13T09:19:33+00:00'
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
  theta: [119.14010495704616, 45.23918403453159, 1.394771898349738, -6.751337689123241, 26.20860092937181, -10.167975481994388,
    22.492331603260578, -13.954227305708542, -5.624511332986642, -11.15596891759243, -8.790164418768699]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 107
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.812538
    mean_j_tot_std: 0.523139
    evaluations: 13993
    generations: 1272
    wall_s: 475.7
    stop: max-evals
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 7
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      - [20, 793]
      - [37, 555]
      broken_at_end: 0
    date: '2026-12-13T09:19:33+00:00'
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
  theta: [119.76113477665709, 64.89135739565697, -12.238406914552872, 4.815287936716081, -2.7047315802636915, -20.628183391743065,
    14.694702046372301, -17.10222995474182, 18.03078792744373, -6.0406094067080485, 8.22193933040979]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 118
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.819371
    mean_j_tot_std: 0.779684
    evaluations: 13993
    generations: 1272
    wall_s: 510.6
    stop: max-evals
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 18
      added:
      - [0, 826]
      - [0, 9]
      - [0, 525]
      - [0, 275]
      - [0, 20]
      - [4, 967]
      - [6, 782]
      - [7, 908]
      - [7, 324]
      - [10, 411]
      - [11, 406]
      - [15, 582]
      - [22, 872]
      - [30, 173]
      - [31, 707]
      - [37, 555]
      - [40, 237]
      - [53, 878]
      broken_at_end: 0
    date: '2026-12-13T09:19:33+00:00'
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
