# homing-design on the dsor vehicle (DSOR-ISR's published model and thrusters) in a 0.5 v_f current: see provenance.
schema: homing-coefficients/1
name: designed-cmaes-n5-dsor
provenance:
  source: 'homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of Omega (Sections 2.2 and 4.1;
    REPRODUCTION.md for the cost)'
  optimiser: CMA-ES (cma 4.6.0, popsize 11)
  cost: max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) over i = 0..n
  constraint: within 3 m of the point by t = 1600 s, from every sampled start
  sample: {size: 100, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0,
      0, 0] about the target'}
  date: '2026-12-14T18:31:10+00:00'
  runs: ['homing-design --lambda 0.05,0.5,0.95 --vehicle dsor --current 0,-0.0331 --samples 100 --seed 1 --arrival-radius
      3 --warm-start coeffs/designed_cmaes_n5_validated.yaml --max-evals 4000 --time-budget 400 --validation 300 --validation-seed
      3 --compare coeffs/table_b8.yaml --heldout 500 --heldout-seed 2 --tol 0 (rows 0.05 and 0.95)', 'homing-design --lambda
      0.5 --vehicle dsor --current 0,-0.0331 --samples 100 --seed 1 --arrival-radius 3 --warm-start <the first run''s table>
      --max-evals 6000 --time-budget 500 --validation 1000 --validation-seed 5 --compare coeffs/table_b8.yaml --heldout 500
      --heldout-seed 2 --tol 0 (row 0.50: the first run''s broke the constraint at 1 of the 500 held-out starts)']
  why: 'benchmarks/sea_world.py: in the sea world (dsor vehicle, GNSS-grade sensors, 0.5 v_f current) the designed lambda
    0.50 rows lost their lead over Table B.8 and every lambda 0.95 set (B.8 included) stopped short of 3 m from most starts:
    the dsor thrusters'' 8.6 % dead zone; designed on the dsor vehicle in a 0.5 v_f current'
series_order: 5
angle_convention: bearing_from_recovery_point
saturation: {lower: -60.0, upper: 60.0}
scenario:
  failed_side: starboard
  dt_s: 0.1
  horizon_s: 1600.0
  initial_radius_m: 100.0
  target: [0.0, 0.0]
  current_mps: [0.0, -0.0331]
  integrator: euler
  arrival_radius_m: 3.0
  latest_arrival_s: null
  final_radius_m: null
  max_coefficient: null
  vehicle: dsor
rows:
- lambda: 0.05
  theta: [250.48741674419398, 58.807700278938235, -128.93784962482522, -82.94180742541587, 1.744050902419938, 6.207548271929248,
    87.37032733634628, 55.189284603980056, 17.03939535107268, 15.242809217621382, -13.417855952044283]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 1.009777
    mean_j_tot_std: 0.268757
    evaluations: 3994
    generations: 363
    wall_s: 204.9
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 300
      seed: 3
      starts_added: 5
      added:
      - [0, 273]
      - [0, 6]
      - [0, 266]
      - [1, 292]
      - [14, 265]
      broken_at_end: 0
    date: '2026-12-14T18:31:10+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, -0.0331]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: null
      final_radius_m: null
      max_coefficient: null
      vehicle: dsor
- lambda: 0.5
  theta: [222.05526640166883, 72.84185318241155, -90.25058919298098, -44.46336968322312, 3.0100953763119636, 7.093536958738824,
    73.45771317095083, 43.85716979556075, 25.76452338209124, 14.933729442496047, -5.360369121959681]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 110
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.959715
    mean_j_tot_std: 0.538431
    evaluations: 5996
    generations: 545
    wall_s: 248.6
    stop: max-evals
    start: {kind: warm, table: /tmp/dsor-design/designed_dsor.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 5
      starts_added: 10
      added:
      - [0, 172]
      - [0, 788]
      - [0, 268]
      - [0, 344]
      - [0, 504]
      - [7, 605]
      - [7, 928]
      - [7, 494]
      - [8, 568]
      - [12, 492]
      broken_at_end: 0
    date: '2026-12-14T18:38:42+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, -0.0331]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: null
      final_radius_m: null
      max_coefficient: null
      vehicle: dsor
- lambda: 0.95
  theta: [123.70592600320829, 54.390631125132174, -24.36320804875559, 5.882889263432889, -3.9871511614660258, 5.895758293245983,
    20.368246154976845, 10.563677605176208, 24.003157509429435, 6.2512099704229005, 11.198231013346659]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 107
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.869438
    mean_j_tot_std: 0.805286
    evaluations: 3994
    generations: 363
    wall_s: 177.3
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 300
      seed: 3
      starts_added: 7
      added:
      - [0, 273]
      - [0, 6]
      - [0, 266]
      - [1, 292]
      - [1, 55]
      - [10, 274]
      - [14, 265]
      broken_at_end: 1
    date: '2026-12-14T18:31:10+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, -0.0331]
      integrator: euler
      arrival_radius_m: 3.0
      latest_arrival_s: null
      final_radius_m: null
      max_coefficient: null
      vehicle: dsor
