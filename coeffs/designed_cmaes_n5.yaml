# Fourier-series coefficients of the homing law (23)-(26), N = 5, designed by
# homing-design --lambda sweep --warm-start coeffs/designed_cmaes_n5_validated.yaml --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient 120 --restarts 4 --validation 1000 --validation-seed 3 --augment 5 --validate-every 20 --max-evals 1500 --time-budget 75.0 --output coeffs/designed_cmaes_n5.yaml --name designed-cmaes-n5 --plots docs/design --predictions --checkpoint /tmp/homing-design-runs/sweep.ckpt --report /tmp/homing-design-runs/sweep.json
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
  command: homing-design --lambda sweep --warm-start coeffs/designed_cmaes_n5_validated.yaml --samples 100 --seed 1 --compare
    coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --latest-arrival 1400 --final-radius 3 --max-coefficient
    120 --restarts 4 --validation 1000 --validation-seed 3 --augment 5 --validate-every 20 --max-evals 1500 --time-budget
    75.0 --output coeffs/designed_cmaes_n5.yaml --name designed-cmaes-n5 --plots docs/design --predictions --checkpoint /tmp/homing-design-runs/sweep.ckpt
    --report /tmp/homing-design-runs/sweep.json
  date: '2026-12-13T09:37:20+00:00'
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
  theta: [119.93808095436378, 29.609603550128554, -23.575952456494623, -22.84050299683045, 11.88967726910167, 1.8278388521035387,
    16.013653871300914, 6.03654683273802, -13.95953166603364, -4.322730339568333, -11.452626871373816]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.760467
    mean_j_tot_std: 0.237515
    evaluations: 1497
    generations: 136
    wall_s: 48.8
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 517]
      - [0, 275]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 259.8, 531.7, 1079.7, 1637.0]
    homing_power_w: 30.5991
    wait_power_w: 28.7659
    hold_power_w: 26.194
- lambda: 0.1
  theta: [119.98769198598316, 30.063995078027645, -22.847800334680127, -23.139483271074823, 13.203777220299699, 0.3830628983118632,
    17.68922384186239, 4.734594855068459, -13.478771880270488, -4.755088186454377, -11.966546597197418]
  provenance:
    lambda: 0.1
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 518213546
    worst_case_j_tot_std: 0.767275
    mean_j_tot_std: 0.270167
    evaluations: 1497
    generations: 136
    wall_s: 52.2
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 517]
      - [0, 275]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 262.9, 538.3, 1087.9, 1636.9]
    homing_power_w: 30.4751
    wait_power_w: 28.3406
    hold_power_w: 26.1959
- lambda: 0.15
  theta: [119.81621758539495, 30.491156790681952, -22.468411472674774, -22.01165896978081, 13.494501137564386, 0.654649411043555,
    17.761961447314004, 3.4976279411257756, -13.671642266290101, -5.728879535408223, -12.253578837694278]
  provenance:
    lambda: 0.15
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2107209330
    worst_case_j_tot_std: 0.773837
    mean_j_tot_std: 0.302334
    evaluations: 1497
    generations: 136
    wall_s: 48.9
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 517]
      - [0, 275]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 263.7, 539.9, 1091.0, 1641.6]
    homing_power_w: 30.442
    wait_power_w: 28.0578
    hold_power_w: 26.1889
- lambda: 0.2
  theta: [119.99910773820912, 30.548445981705044, -23.014192039322165, -23.552219635731678, 14.234706976767535, -1.0461792735525928,
    20.540907944118636, 3.610489031831756, -12.231035772406988, -5.170787858771341, -12.742990174173283]
  provenance:
    lambda: 0.2
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 387778328
    worst_case_j_tot_std: 0.780101
    mean_j_tot_std: 0.333777
    evaluations: 1497
    generations: 136
    wall_s: 49.9
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 252.3, 533.1, 1088.2, 1648.0]
    homing_power_w: 30.2824
    wait_power_w: 27.7576
    hold_power_w: 26.1939
- lambda: 0.25
  theta: [119.97331142587483, 31.97543999675176, -20.92911052089736, -20.840567975370675, 14.853359831046157, -0.5705091245623779,
    18.941299499645968, 1.4307123701162132, -13.75660728863872, -6.682565166273632, -13.279468821200881]
  provenance:
    lambda: 0.25
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3618103840
    worst_case_j_tot_std: 0.786109
    mean_j_tot_std: 0.365152
    evaluations: 1497
    generations: 136
    wall_s: 50.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.05, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 252.8, 534.1, 1090.1, 1634.9]
    homing_power_w: 30.2668
    wait_power_w: 27.5738
    hold_power_w: 26.1935
- lambda: 0.3
  theta: [119.99985978140074, 43.60332194023601, -0.9087659190354707, -7.006230145844883, 24.30985322206087, -7.829981866764608,
    20.416475320509473, -13.99381849255821, -5.8808142176176315, -12.405506551494438, -7.393982117973498]
  provenance:
    lambda: 0.3
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 144171489
    worst_case_j_tot_std: 0.791834
    mean_j_tot_std: 0.394959
    evaluations: 1497
    generations: 136
    wall_s: 52.7
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 258.6, 540.7, 1092.8, 1644.0]
    homing_power_w: 30.0538
    wait_power_w: 27.1803
    hold_power_w: 26.1916
- lambda: 0.35
  theta: [119.8904459400499, 44.22001461283323, -0.19808801857448033, -6.796247411566428, 26.19241304460653, -7.435667079081488,
    23.255199609436495, -12.423623569972175, -4.5147660125308375, -11.405343081007924, -7.652583409633864]
  provenance:
    lambda: 0.35
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1285905314
    worst_case_j_tot_std: 0.797343
    mean_j_tot_std: 0.425581
    evaluations: 1497
    generations: 136
    wall_s: 49.5
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 258.6, 536.3, 1094.6, 1658.1]
    homing_power_w: 29.8704
    wait_power_w: 27.0816
    hold_power_w: 26.1916
- lambda: 0.4
  theta: [119.35474170361924, 44.789359597407845, 0.42336645124319766, -6.217334165953897, 24.877549557216543, -9.13674702861136,
    21.43047357552584, -14.471402936415984, -5.356754124938768, -12.033261310041704, -8.053649882510234]
  provenance:
    lambda: 0.4
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3766378056
    worst_case_j_tot_std: 0.802397
    mean_j_tot_std: 0.456293
    evaluations: 1497
    generations: 136
    wall_s: 49.5
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 258.8, 536.5, 1095.0, 1658.8]
    homing_power_w: 29.8631
    wait_power_w: 27.0136
    hold_power_w: 26.1843
- lambda: 0.45
  theta: [118.72863669600115, 44.361007695062284, 0.6101735140620481, -7.465150487806591, 26.353337783444534, -9.466791211448939,
    23.33787058156112, -12.770831937361521, -5.314705324344043, -10.670276687851276, -8.878350751711967]
  provenance:
    lambda: 0.45
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2622753169
    worst_case_j_tot_std: 0.807353
    mean_j_tot_std: 0.486775
    evaluations: 1497
    generations: 136
    wall_s: 49.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 264.9, 543.0, 1104.4, 1657.8]
    homing_power_w: 29.6951
    wait_power_w: 26.9887
    hold_power_w: 26.0
- lambda: 0.5
  theta: [119.14010495704616, 45.23918403453159, 1.394771898349738, -6.751337689123241, 26.20860092937181, -10.167975481994388,
    22.492331603260578, -13.954227305708542, -5.624511332986642, -11.15596891759243, -8.790164418768699]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.812006
    mean_j_tot_std: 0.517631
    evaluations: 1497
    generations: 136
    wall_s: 54.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 264.8, 543.0, 1104.4, 1658.0]
    homing_power_w: 29.694
    wait_power_w: 26.9869
    hold_power_w: 26.0
- lambda: 0.55
  theta: [119.86651317048991, 45.05134155159456, 1.3158442990885322, -9.811348049642117, 27.482114881329643, -12.438045491235508,
    24.010752412027383, -12.002257941027748, -7.3075724451226325, -8.832866587400547, -11.184448994347909]
  provenance:
    lambda: 0.55
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2972321094
    worst_case_j_tot_std: 0.816455
    mean_j_tot_std: 0.548211
    evaluations: 1497
    generations: 136
    wall_s: 50.5
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 273.6, 558.1, 1106.3, 1674.9]
    homing_power_w: 29.537
    wait_power_w: 26.9929
    hold_power_w: 26.188
- lambda: 0.6
  theta: [119.98627050804052, 48.68308718539169, 1.8433042492802252, -3.2286291791771, 24.75995383594504, -8.951604616721909,
    22.50667132334405, -12.20750300272163, -3.645239194462707, -9.653346730218008, -8.006255628535458]
  provenance:
    lambda: 0.6
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1180579049
    worst_case_j_tot_std: 0.820648
    mean_j_tot_std: 0.578677
    evaluations: 1497
    generations: 136
    wall_s: 61.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 272.7, 540.7, 1111.4, 1674.0]
    homing_power_w: 29.4762
    wait_power_w: 26.9801
    hold_power_w: 26.1901
- lambda: 0.65
  theta: [119.98267443549, 51.80146029743096, 3.9796867774438947, -2.0397356388052934, 24.209083157130134, -12.791942054253074,
    21.494347020356646, -15.14131894773606, -2.078307232562998, -9.833168552424645, -6.715021971544669]
  provenance:
    lambda: 0.65
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3069565173
    worst_case_j_tot_std: 0.824109
    mean_j_tot_std: 0.608051
    evaluations: 1497
    generations: 136
    wall_s: 52.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 517]
      - [0, 275]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 270.0, 566.6, 1127.3, 1699.2]
    homing_power_w: 29.0843
    wait_power_w: 26.9694
    hold_power_w: 26.1883
- lambda: 0.7
  theta: [119.61182108835223, 50.458747101370264, 5.009766270596986, -4.510911561348538, 26.853325286530094, -14.671237881430661,
    23.040652519314353, -15.037778839438833, -3.1920506677143816, -9.102734861528083, -7.727806785971681]
  provenance:
    lambda: 0.7
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2731396231
    worst_case_j_tot_std: 0.827335
    mean_j_tot_std: 0.638453
    evaluations: 1497
    generations: 136
    wall_s: 55.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.5, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 826]
      - [0, 9]
      - [0, 623]
      - [0, 275]
      - [0, 517]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 271.0, 566.6, 1123.9, 1702.2]
    homing_power_w: 29.1157
    wait_power_w: 26.9305
    hold_power_w: 26.1813
- lambda: 0.75
  theta: [119.12758136141794, 54.01123426493833, -12.718086532584293, -2.4349461457061286, 3.610729921838214, -15.491307256612558,
    18.949523782247727, -12.298480766540168, 11.673011410289185, -5.7387242977543265, 1.660175469307274]
  provenance:
    lambda: 0.75
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 3581607807
    worst_case_j_tot_std: 0.829135
    mean_j_tot_std: 0.666167
    evaluations: 1497
    generations: 136
    wall_s: 50.0
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 9]
      - [0, 826]
      - [0, 623]
      - [0, 275]
      - [0, 20]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 286.0, 586.9, 1170.4, 1764.2]
    homing_power_w: 28.5096
    wait_power_w: 26.8812
    hold_power_w: 26.0
- lambda: 0.8
  theta: [119.6563161391829, 56.042650215961196, -17.045912736112502, -2.38646485932372, -2.210732677884624, -17.837691816870258,
    17.803123907284252, -12.514573149365894, 15.459064419448735, -4.810945761582069, 4.293610286223556]
  provenance:
    lambda: 0.8
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 153846339
    worst_case_j_tot_std: 0.830203
    mean_j_tot_std: 0.694573
    evaluations: 1497
    generations: 136
    wall_s: 51.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 9]
      - [0, 826]
      - [0, 623]
      - [0, 275]
      - [0, 20]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 281.3, 593.9, 1202.5, 1810.3]
    homing_power_w: 28.2077
    wait_power_w: 26.842
    hold_power_w: 26.0
- lambda: 0.85
  theta: [119.99889130513742, 59.95012258286744, -11.691079932944321, 1.5962523903577859, 1.5152376186912868, -17.966486234785208,
    17.972792608444124, -15.346273580819393, 16.2866140385575, -6.555988131711467, 5.734723786757108]
  provenance:
    lambda: 0.85
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1383969401
    worst_case_j_tot_std: 0.829572
    mean_j_tot_std: 0.722195
    evaluations: 1497
    generations: 136
    wall_s: 53.7
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 9]
      - [0, 826]
      - [0, 623]
      - [0, 275]
      - [0, 20]
      broken_at_end: 1
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 300.3, 618.3, 1252.6, 1886.1]
    homing_power_w: 27.8563
    wait_power_w: 26.8274
    hold_power_w: 26.0
- lambda: 0.9
  theta: [119.48488054571015, 61.66781049601697, -15.204262148630782, -0.8079605115689861, -4.984099385076155, -23.969132126137914,
    12.612464414019517, -17.054622355833683, 13.721678252361798, -4.6513261063717275, 4.737626492260178]
  provenance:
    lambda: 0.9
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 999720044
    worst_case_j_tot_std: 0.826307
    mean_j_tot_std: 0.748628
    evaluations: 1497
    generations: 136
    wall_s: 53.4
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 9]
      - [0, 826]
      - [0, 525]
      - [0, 623]
      - [0, 275]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 314.9, 670.7, 1357.3, 2021.4]
    homing_power_w: 27.4293
    wait_power_w: 26.7822
    hold_power_w: 26.0
- lambda: 0.95
  theta: [118.59154687375448, 64.5332056220849, -12.389163671594044, 5.3562997584363155, -4.41252736559353, -21.153598226967052,
    11.552386103138282, -18.76079146718605, 16.10135326192606, -6.606013417156708, 8.075717032705699]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 105
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.818978
    mean_j_tot_std: 0.774869
    evaluations: 1497
    generations: 136
    wall_s: 51.9
    stop: max-evals
    start: {kind: warm, table: coeffs/designed_cmaes_n5_validated.yaml, lambda: 0.95, sigma0: 2.0}
    validation:
      size: 1000
      seed: 3
      starts_added: 5
      added:
      - [0, 9]
      - [0, 826]
      - [0, 275]
      - [0, 525]
      - [0, 20]
      broken_at_end: 0
    date: '2026-12-13T09:37:20+00:00'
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
    reach_time_s: [0.0, 335.8, 701.5, 1399.3, 2097.8]
    homing_power_w: 27.265
    wait_power_w: 26.7823
    hold_power_w: 26.0
predictions: {method: sim_bridge.predictions.predict_row (see that module), arrival_radius_m: 3.0, computed: '2026-12-13'}
