# Fourier-series coefficients of the homing law (23)-(26), N = 5, extended: LawShape(rate_order=5, rate_scale=0.1, surge_order=5, surge_scale=0.2, hold_s=0.5), designed by
# homing-design --lambda 0.05,0.5 --no-chain --warm-start docs/design/extended_stage_a.yaml --rate-order 5 --surge-order 5 --hold 0.5 --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --validation 1000 --validation-seed 3 --augment 5 --validate-every 20 --max-evals 14000 --time-budget 480 --output coeffs/designed_extended_n5.yaml --report docs/design/designed_extended_n5_report.json
# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.
schema: homing-coefficients/3
name: designed-cmaes-n5
rate_series: {order: 5, scale_radps: 0.1}
surge_series: {order: 5, scale_mps: 0.2}
hold_s: 0.5
provenance:
  source: 'homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of Omega (Sections 2.2 and 4.1;
    REPRODUCTION.md for the cost)'
  optimiser: CMA-ES (cma 4.6.0, popsize 14)
  cost: max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) over i = 0..n
  constraint: within 3 m of the point by t = 1400 s and within 3 m at T_f = 1600 s, from every sampled start; |theta_k| <=
    120
  sample: {size: 100, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0,
      0, 0] about the target'}
  command: homing-design --lambda 0.05,0.5 --no-chain --warm-start docs/design/extended_stage_a.yaml --rate-order 5 --surge-order
    5 --hold 0.5 --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival
    1400 --final-radius 3 --max-coefficient 120 --restarts 4 --validation 1000 --validation-seed 3 --augment 5 --validate-every
    20 --max-evals 14000 --time-budget 480 --output coeffs/designed_extended_n5.yaml --report docs/design/designed_extended_n5_report.json
  date: '2026-12-15T06:13:00+00:00'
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
  vehicle: paper
rows:
- lambda: 0.05
  theta: [115.3776141140422, -119.82369857708917, -93.07425446753346, 18.403821684769554, -84.48828652310611, -4.85162372141022,
    -91.72010829545393, -39.80361774421897, -32.62563143358098, -79.7317744109661, -99.41123464812168]
  rate_theta: [119.64878378299586, 119.29254008872728, -117.05483581288492, -26.512154275957588, -3.125168938011864, -82.5760527450468,
    69.22706252574555, -5.5780096259945875, 68.94371902972625, 43.58072801888275, 21.622226584504247]
  surge_theta: [85.40318296390575, 119.9153247387025, 108.10242274327993, 0.4278617209069199, 21.695796581504744, 108.52523544696146,
    28.573644671353026, 3.8540207932344703, -16.061973569008675, -41.630665189779776, 77.49732811640763]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 188
    optimiser: CMA-ES (cma 4.6.0, popsize 14)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.763201
    mean_j_tot_std: 0.237991
    evaluations: 10389
    generations: 742
    wall_s: 479.5
    stop: time-budget
    start: {kind: warm, table: docs/design/extended_stage_a.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 88
      added:
      - [0, 969]
      - [0, 783]
      - [0, 669]
      - [0, 711]
      - [0, 802]
      - [1, 313]
      - [1, 727]
      - [1, 819]
      - [1, 921]
      - [1, 497]
      - [2, 831]
      - [2, 35]
      - [2, 760]
      - [2, 255]
      - [2, 488]
      - [3, 449]
      - [3, 631]
      - [3, 296]
      - [3, 531]
      - [4, 726]
      - [4, 157]
      - [4, 776]
      - [4, 152]
      - [5, 878]
      - [5, 839]
      - [6, 941]
      - [7, 847]
      - [7, 311]
      - [7, 288]
      - [7, 627]
      - [7, 340]
      - [8, 594]
      - [8, 169]
      - [8, 391]
      - [8, 755]
      - [8, 25]
      - [9, 412]
      - [9, 486]
      - [9, 258]
      - [10, 217]
      - [10, 409]
      - [10, 817]
      - [10, 593]
      - [11, 455]
      - [12, 470]
      - [12, 200]
      - [12, 333]
      - [12, 400]
      - [12, 525]
      - [13, 703]
      - [13, 862]
      - [14, 713]
      - [14, 875]
      - [14, 86]
      - [15, 25]
      - [16, 423]
      - [16, 28]
      - [17, 983]
      - [18, 734]
      - [18, 357]
      - [19, 63]
      - [19, 188]
      - [20, 65]
      - [21, 682]
      - [21, 788]
      - [22, 933]
      - [24, 709]
      - [24, 748]
      - [25, 894]
      - [26, 898]
      - [28, 707]
      - [28, 498]
      - [28, 483]
      - [29, 752]
      - [29, 901]
      - [30, 105]
      - [30, 473]
      - [31, 586]
      - [31, 160]
      - [32, 934]
      - [32, 436]
      - [33, 788]
      - [33, 255]
      - [33, 382]
      - [33, 568]
      - [33, 848]
      - [34, 213]
      - [34, 986]
      broken_at_end: 4
    date: '2026-12-15T06:13:00+00:00'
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
      vehicle: paper
- lambda: 0.5
  theta: [119.91383295043798, -79.6467776433044, -51.24104346837658, 49.87152827726604, 22.61859757167549, 117.77654025006764,
    -41.77668696404967, 119.77660037784294, -49.99969819066971, 58.31901806409123, -12.694137954631904]
  rate_theta: [113.51750050135928, 88.3489194175486, 19.33570930874074, 25.549479205915645, 22.488946828758113, -2.096227631718704,
    4.036329264741708, -31.323785948006616, -16.453650173384325, -29.647219879856454, 21.42075289634113]
  surge_theta: [17.484321270058828, 119.94167851926677, -25.17167001216927, -106.37587525455507, -36.176428538410036, -119.82605036164269,
    117.82393248023364, -76.53087411266893, 87.98192251398729, -24.89631938653613, 4.062103243412633]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 133
    optimiser: CMA-ES (cma 4.6.0, popsize 14)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.81495
    mean_j_tot_std: 0.537903
    evaluations: 13329
    generations: 952
    wall_s: 479.8
    stop: time-budget
    start: {kind: warm, table: docs/design/extended_stage_a.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 33
      added:
      - [0, 745]
      - [0, 826]
      - [0, 9]
      - [0, 20]
      - [0, 275]
      - [2, 914]
      - [2, 632]
      - [2, 255]
      - [2, 524]
      - [3, 622]
      - [5, 609]
      - [5, 986]
      - [8, 170]
      - [8, 98]
      - [10, 549]
      - [13, 861]
      - [14, 567]
      - [14, 494]
      - [15, 670]
      - [16, 841]
      - [19, 362]
      - [28, 171]
      - [29, 116]
      - [32, 113]
      - [32, 981]
      - [32, 874]
      - [37, 555]
      - [39, 56]
      - [39, 29]
      - [40, 482]
      - [41, 254]
      - [42, 33]
      - [44, 491]
      broken_at_end: 0
    date: '2026-12-15T06:13:00+00:00'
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
      vehicle: paper
