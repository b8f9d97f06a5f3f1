# Fourier-series coefficients of the homing law (23)-(26), N = 5, designed by
# homing-design --lambda sweep --warm-start coeffs/designed_cmaes_n5_cold_strict.yaml --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --max-evals 2500 --time-budget 120.0 --output coeffs/designed_cmaes_n5.yaml --name designed-cmaes-n5 --plots docs/design --predictions --checkpoint /tmp/homing-design-runs/sweep.ckpt --report /tmp/homing-design-runs/sweep.json
# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.
schema: homing-coefficients/1
name: designed-cmaes-n5
provenance:
  source: 'homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of Omega (Sections 2.2 and 4.1;
    REPRODUCTION.md for the cost)'
  optimiser: CMA-ES (cma 4.6.0, popsize 11)
  cost: max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) over i = 0..n
  constraint: within 3 m of the point by t = 1400 s and within 3 m at T_f = 1600 s, from every sampled start; |theta_k| <=
    120
  sample: {size: 100, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0,
      0, 0] about the target'}
  command: homing-design --lambda sweep --warm-start coeffs/designed_cmaes_n5_cold_strict.yaml --samples 100 --seed 1 --compare
    coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient
    120 --restarts 4 --max-evals 2500 --time-budget 120.0 --output coeffs/designed_cmaes_n5.yaml --name designed-cmaes-n5
    --plots docs/design --predictions --checkpoint /tmp/homing-design-runs/sweep.ckpt --report /tmp/homing-design-runs/sweep.json
  date: '2026-12-13T07:04:31+00:00'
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
    evaluations: 2498
    generations: 227
    wall_s: 91.9
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.05, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 259.7, 531.6, 1079.9, 1637.1]
    homing_power_w: 30.5992
    wait_power_w: 29.7974
    hold_power_w: 26.1929
- lambda: 0.1
  theta: [119.91193773556111, 26.14116872332141, -30.39427317916432, -27.30400111020484, 8.929978059636579, 3.6941089368345215,
    19.540722198859473, 9.83373111036985, -9.909027654190808, -3.4841370288615376, -10.155354491006214]
  provenance:
    lambda: 0.1
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 518213546
    worst_case_j_tot_std: 0.714848
    mean_j_tot_std: 0.24751
    evaluations: 2498
    generations: 227
    wall_s: 112.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.05, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 260.3, 533.0, 1082.4, 1641.2]
    homing_power_w: 30.5672
    wait_power_w: 29.1476
    hold_power_w: 26.1953
- lambda: 0.15
  theta: [119.99720933633492, 26.693388368982756, -29.36912651723091, -27.9524815163292, 10.575532718156984, 1.585655522373586,
    21.6198337036476, 7.961185369221582, -9.099309383497145, -4.234504126479796, -10.594313357245772]
  provenance:
    lambda: 0.15
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2107209330
    worst_case_j_tot_std: 0.724612
    mean_j_tot_std: 0.280878
    evaluations: 2498
    generations: 227
    wall_s: 81.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.05, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 265.0, 527.9, 1082.7, 1637.0]
    homing_power_w: 30.3789
    wait_power_w: 28.5937
    hold_power_w: 26.1937
- lambda: 0.2
  theta: [119.99500403143338, 27.6941040438696, -26.965562005388257, -26.222736731316708, 12.517221184793256, 1.0956589395880942,
    21.95864598867211, 5.237204863809605, -9.241920785092343, -5.8604295084327696, -10.67273393003571]
  provenance:
    lambda: 0.2
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 387778328
    worst_case_j_tot_std: 0.733903
    mean_j_tot_std: 0.313881
    evaluations: 2498
    generations: 227
    wall_s: 79.6
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.05, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 265.4, 528.6, 1083.9, 1633.6]
    homing_power_w: 30.3607
    wait_power_w: 28.223
    hold_power_w: 26.1913
- lambda: 0.25
  theta: [119.74373093246035, 32.00411438205502, -19.45947764127776, -21.405316281940472, 16.51442894988374, -1.84081121974949,
    23.20295504145309, -0.38020527782193025, -6.5462463687833194, -7.994179968092872, -9.142833746305662]
  provenance:
    lambda: 0.25
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3618103840
    worst_case_j_tot_std: 0.742946
    mean_j_tot_std: 0.34586
    evaluations: 2498
    generations: 227
    wall_s: 85.8
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.05, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 255.3, 534.3, 1085.5, 1646.6]
    homing_power_w: 30.1714
    wait_power_w: 27.8349
    hold_power_w: 26.1925
- lambda: 0.3
  theta: [119.68518914153535, 40.99795597818388, -3.1867343031280573, -7.847412235035413, 25.390940741805537, -2.3434269938059815,
    24.44876643249525, -9.36854305850367, -1.680244512571503, -12.041883943006605, -5.140292729487205]
  provenance:
    lambda: 0.3
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 144171489
    worst_case_j_tot_std: 0.751445
    mean_j_tot_std: 0.377566
    evaluations: 2498
    generations: 227
    wall_s: 85.7
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 256.3, 535.8, 1088.3, 1650.5]
    homing_power_w: 30.1362
    wait_power_w: 27.5068
    hold_power_w: 26.0
- lambda: 0.35
  theta: [118.13915418003512, 42.94398044416615, -1.1566095982419422, -4.609197368304381, 25.077878139147334, -2.554987722145357,
    24.466342919852266, -10.647541379222448, 0.4641655129924938, -12.266816033328409, -3.978109903328225]
  provenance:
    lambda: 0.35
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1285905314
    worst_case_j_tot_std: 0.759817
    mean_j_tot_std: 0.409124
    evaluations: 2498
    generations: 227
    wall_s: 84.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 256.3, 547.4, 1091.4, 1649.9]
    homing_power_w: 29.9351
    wait_power_w: 27.3078
    hold_power_w: 26.1898
- lambda: 0.4
  theta: [118.31741142916347, 44.86123175398312, 0.7942514231851647, -2.0356862263878828, 25.633845067938623, -2.75966630954904,
    24.883992455337953, -12.031023850361393, 2.085518127531485, -12.725249442424664, -3.068856265886777]
  provenance:
    lambda: 0.4
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3766378056
    worst_case_j_tot_std: 0.767731
    mean_j_tot_std: 0.440995
    evaluations: 2498
    generations: 227
    wall_s: 79.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 262.1, 547.9, 1092.1, 1651.0]
    homing_power_w: 29.9183
    wait_power_w: 27.1879
    hold_power_w: 26.188
- lambda: 0.45
  theta: [118.7488010010011, 47.22998565290596, 2.42344434743141, 0.3667739169780568, 26.901056183749116, -2.1289870715210193,
    26.930739071894408, -11.375885539246338, 4.198769145043603, -12.100256727127615, -2.55552020952243]
  provenance:
    lambda: 0.45
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2622753169
    worst_case_j_tot_std: 0.775371
    mean_j_tot_std: 0.472104
    evaluations: 2498
    generations: 227
    wall_s: 76.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 263.1, 539.1, 1096.7, 1663.4]
    homing_power_w: 29.7156
    wait_power_w: 27.0525
    hold_power_w: 26.1872
- lambda: 0.5
  theta: [119.11995759913574, 48.32423220042224, -0.8910363460478936, -0.3227784449153391, 22.840774208620264, -3.925588341716261,
    26.899499780165367, -10.93123270582788, 6.632264351901479, -10.989122131990717, -1.6849717649112645]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.78271
    mean_j_tot_std: 0.503224
    evaluations: 2498
    generations: 227
    wall_s: 76.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 269.7, 553.5, 1103.8, 1669.3]
    homing_power_w: 29.4913
    wait_power_w: 26.9742
    hold_power_w: 26.1807
- lambda: 0.55
  theta: [119.75433963942473, 50.14811573030625, -1.1273909053252145, 1.9330087611099165, 20.208711678041478, -3.8672807401570086,
    23.392588206709227, -12.117568625158318, 4.790402424950375, -11.553334358349682, -2.1042880080883353]
  provenance:
    lambda: 0.55
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2972321094
    worst_case_j_tot_std: 0.789636
    mean_j_tot_std: 0.534988
    evaluations: 2498
    generations: 227
    wall_s: 75.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 269.9, 553.8, 1120.2, 1670.0]
    homing_power_w: 29.4844
    wait_power_w: 26.9444
    hold_power_w: 26.0
- lambda: 0.6
  theta: [118.0122000574063, 51.114436761862535, 1.9656184791131706, 2.981097743974399, 22.581920691893917, -5.132766825958641,
    26.3793930906479, -12.07792688145272, 8.645974728790488, -10.471275097186666, -0.3241298028206271]
  provenance:
    lambda: 0.6
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1180579049
    worst_case_j_tot_std: 0.796152
    mean_j_tot_std: 0.566253
    evaluations: 2498
    generations: 227
    wall_s: 75.3
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 260.9, 553.0, 1129.5, 1689.2]
    homing_power_w: 29.2554
    wait_power_w: 26.9352
    hold_power_w: 26.1855
- lambda: 0.65
  theta: [111.11731477252823, 47.935801614304886, 1.367091004402131, 3.705228765297372, 20.17896197691785, -2.5476325329000353,
    24.619909287506182, -8.354799240843462, 7.894756029903824, -8.33307524147144, -1.0925768384284626]
  provenance:
    lambda: 0.65
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3069565173
    worst_case_j_tot_std: 0.802237
    mean_j_tot_std: 0.597335
    evaluations: 2498
    generations: 227
    wall_s: 75.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 268.5, 563.9, 1141.6, 1702.0]
    homing_power_w: 29.0244
    wait_power_w: 26.9233
    hold_power_w: 26.0
- lambda: 0.7
  theta: [117.6802649743606, 54.041367898303264, 0.9258257292417889, 5.5789207896735205, 20.577175344287653, -3.3597444990909837,
    28.12786163865295, -7.322557794919574, 12.216280486932256, -6.800151068253427, 0.4239137827277434]
  provenance:
    lambda: 0.7
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2731396231
    worst_case_j_tot_std: 0.80762
    mean_j_tot_std: 0.628123
    evaluations: 2498
    generations: 227
    wall_s: 75.5
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.5, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 271.4, 564.3, 1154.5, 1727.1]
    homing_power_w: 28.8157
    wait_power_w: 26.9137
    hold_power_w: 26.0
- lambda: 0.75
  theta: [90.55451766223331, 35.198855119289526, -6.852706649809732, -0.5207299008018413, 5.146808558084954, -2.7163841964813034,
    10.78249091705171, -4.415831616088838, -0.12168767323062846, -4.737448696483172, -4.095930950817827]
  provenance:
    lambda: 0.75
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3581607807
    worst_case_j_tot_std: 0.812692
    mean_j_tot_std: 0.658527
    evaluations: 2498
    generations: 227
    wall_s: 76.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.95, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 281.3, 579.1, 1174.4, 1746.6]
    homing_power_w: 28.5765
    wait_power_w: 26.887
    hold_power_w: 26.0
- lambda: 0.8
  theta: [87.84129206590953, 36.130442156889075, -4.942262273391923, -0.3209821614926391, 5.615915980923056, -5.66514984723549,
    12.041226584000414, -5.254614742684811, 3.2057087426063053, -3.688786141033131, -2.1864452933868805]
  provenance:
    lambda: 0.8
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 153846339
    worst_case_j_tot_std: 0.816199
    mean_j_tot_std: 0.687795
    evaluations: 2498
    generations: 227
    wall_s: 78.8
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.95, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 283.2, 599.1, 1216.2, 1829.7]
    homing_power_w: 28.1464
    wait_power_w: 26.8533
    hold_power_w: 26.0
- lambda: 0.85
  theta: [85.3972282109526, 38.124646763278264, -14.52678996681692, 3.712826071089031, -11.663134686031375, -3.2645548109130442,
    -4.751665675680849, -3.5588030583120576, -6.683039664085994, -2.27358790138879, -5.403366367517237]
  provenance:
    lambda: 0.85
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1383969401
    worst_case_j_tot_std: 0.817905
    mean_j_tot_std: 0.715802
    evaluations: 2498
    generations: 227
    wall_s: 81.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.95, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 309.9, 639.2, 1298.1, 1959.7]
    homing_power_w: 27.6243
    wait_power_w: 26.7963
    hold_power_w: 26.0
- lambda: 0.9
  theta: [64.09010453502754, 24.990017738365495, -6.038690778181093, -0.6651974893235985, -2.0344458121181033, -3.2228249824946724,
    3.034491677602879, -1.2300175971276441, -0.5000407922682866, -0.5182442169540963, -2.5807593211664224]
  provenance:
    lambda: 0.9
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 999720044
    worst_case_j_tot_std: 0.816024
    mean_j_tot_std: 0.742196
    evaluations: 2498
    generations: 227
    wall_s: 80.8
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.95, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 365.0, 709.2, 1444.1, 2174.1]
    homing_power_w: 27.0654
    wait_power_w: 26.7298
    hold_power_w: 26.0
- lambda: 0.95
  theta: [61.18361931593965, 23.26541843368601, -5.575801454973742, -0.6913908364920479, -1.4992028565300812, -2.6541928416314873,
    2.8447726292549635, -0.5691117764082914, -0.5136237117188764, -0.33737375630062316, -2.259491427047914]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.809953
    mean_j_tot_std: 0.769842
    evaluations: 2498
    generations: 227
    wall_s: 77.1
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_cold_strict.yaml, lambda: 0.95, sigma0: 2.0}
    date: '2026-12-13T07:04:31+00:00'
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
  prediction:
    distances_m: [3.0, 25.0, 50.0, 100.0, 150.0]
    reach_time_s: [0.0, 376.1, 727.4, 1476.5, 2227.8]
    homing_power_w: 26.9655
    wait_power_w: 26.7235
    hold_power_w: 26.0
predictions: {method: sim_bridge.predictions.predict_row (see that module), arrival_radius_m: 3.0, computed: '2026-12-13'}
