# Fourier-series coefficients of the homing law (23)-(26), N = 5, extended: LawShape(rate_order=5, rate_scale=0.1, surge_order=5, surge_scale=0.2, hold_s=0.5), designed by
# homing-design --lambda 0.05,0.5,0.95 --no-chain --warm-start docs/design/extended_seed_chi0w.yaml --rate-order 5 --surge-order 5 --hold 0.5 --samples 16 --seed 1 --sigma0 5 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 2 --max-evals 30000 --time-budget 200 --output docs/design/extended_stage_a.yaml --report docs/design/extended_stage_a_report.json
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
  sample: {size: 16, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0, 0,
      0] about the target'}
  command: homing-design --lambda 0.05,0.5,0.95 --no-chain --warm-start docs/design/extended_seed_chi0w.yaml --rate-order
    5 --surge-order 5 --hold 0.5 --samples 16 --seed 1 --sigma0 5 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient
    120 --restarts 2 --max-evals 30000 --time-budget 200 --output docs/design/extended_stage_a.yaml --report docs/design/extended_stage_a_report.json
  date: '2026-12-15T05:32:12+00:00'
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
  theta: [95.38045387657994, -116.7294918070815, -58.75624851166944, 59.27616823470614, -104.94102600448468, 13.972717417075016,
    -93.02142581810838, 2.341972369676958, -58.50930088774634, -26.754856284168852, -119.88748410285798]
  rate_theta: [119.24350038155102, 115.99613017292678, -110.88032915533512, -39.675350469411015, 17.856430731106908, -110.47482744550129,
    60.765908194481796, -57.47982217875125, 57.7416408713774, 25.217620769765034, 29.87439481251578]
  surge_theta: [86.4411244783403, 108.3217233884732, 84.94940671970525, -19.636836567532335, 8.262667484480588, 111.41830067759486,
    17.99907826818935, 11.18458064826565, 1.8532483122041015, -66.69252814985606, 79.73890179468006]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 16
    optimiser: CMA-ES (cma 4.6.0, popsize 14)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.676051
    mean_j_tot_std: 0.190567
    evaluations: 23115
    generations: 1651
    wall_s: 199.9
    stop: time-budget
    start: {kind: warm, table: docs/design/extended_seed_chi0w.yaml, lambda: 0.05, sigma0: 5.0}
    date: '2026-12-15T05:32:12+00:00'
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
  theta: [119.50564411501819, -72.601669922767, -45.47170702321906, 76.67968520264776, -8.455431507605269, 97.48826557828028,
    -69.93754952341637, 118.0824127949087, -46.65768843853434, 83.15186930172533, -16.846415046584056]
  rate_theta: [74.23891120805133, 70.74746627812372, 21.771252850186386, 10.63755460424228, 38.68175003636407, 28.378767869987307,
    -13.186737032443638, -15.282380108322483, -63.7642856059957, -47.12695365970312, -15.854620722143371]
  surge_theta: [23.91324694350241, 119.40478010527943, -51.85035922871066, -119.93400149986238, -54.66110723702559, -117.22080463475497,
    115.7874821635181, -77.54769875168572, 86.68582531573742, -30.918822987954282, 17.106036244730035]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 16
    optimiser: CMA-ES (cma 4.6.0, popsize 14)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.767822
    mean_j_tot_std: 0.486735
    evaluations: 26867
    generations: 1919
    wall_s: 199.9
    stop: time-budget
    start: {kind: warm, table: docs/design/extended_seed_chi0w.yaml, lambda: 0.5, sigma0: 5.0}
    date: '2026-12-15T05:32:12+00:00'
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
- lambda: 0.95
  theta: [98.85027163413173, -83.71767546134446, 65.20008744378188, 4.536677019445245, 111.4613847746709, 78.06674652432243,
    99.6668149847746, 90.55856434255665, 69.7034846248139, 37.84987828410635, 9.847122428124406]
  rate_theta: [21.29766756758478, 17.529116504873347, -20.067509421781846, 34.46002261246108, 20.31964679533209, 17.593686308095187,
    8.822164803671463, 19.29490994261354, 3.742941389332642, 9.073291462795307, 16.63342476030452]
  surge_theta: [-117.82354027227119, 109.3651746106785, -30.458919082220465, -73.62743342285675, -108.40610252684556, -81.08865807456536,
    -63.832202819279736, -89.65691002825783, -54.823189325255925, -36.58818005460508, -11.377469068742148]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 16
    optimiser: CMA-ES (cma 4.6.0, popsize 14)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.810712
    mean_j_tot_std: 0.775578
    evaluations: 26181
    generations: 1870
    wall_s: 199.9
    stop: time-budget
    start: {kind: warm, table: docs/design/extended_seed_chi0w.yaml, lambda: 0.95, sigma0: 5.0}
    date: '2026-12-15T05:32:12+00:00'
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
