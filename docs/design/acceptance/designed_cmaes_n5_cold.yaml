# Fourier-series coefficients of the homing law (23)-(26), N = 5, designed by
# homing-design --lambda 0.05,0.5,0.95 --no-chain --start reference --samples 100 --seed 1 --compare coeffs/table_b8.yaml --heldout 1000 --heldout-seed 2 --tol 0 --max-evals 14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_cold.yaml --name designed-cmaes-n5-cold --checkpoint /tmp/homing-design-runs/cold.ckpt --report /tmp/homing-design-runs/cold.json
# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.
schema: homing-coefficients/1
name: designed-cmaes-n5-cold
provenance:
  source: 'homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of Omega (Sections 2.2 and 4.1;
    REPRODUCTION.md for the cost)'
  optimiser: CMA-ES (cma 4.6.0, popsize 11)
  cost: max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) over i = 0..n
  constraint: within 3 m of the point before T_f from every sampled start
  sample: {size: 100, seed: 1, generator: numpy PCG64, initial_radius_m: 100.0, law: 'chi0 = [R0 rand1, 0, 2 pi rand2, 0,
      0, 0] about the target'}
  command: homing-design --lambda 0.05,0.5,0.95 --no-chain --start reference --samples 100 --seed 1 --compare coeffs/table_b8.yaml
    --heldout 1000 --heldout-seed 2 --tol 0 --max-evals 14000 --time-budget 590.0 --output coeffs/designed_cmaes_n5_cold.yaml
    --name designed-cmaes-n5-cold --checkpoint /tmp/homing-design-runs/cold.ckpt --report /tmp/homing-design-runs/cold.json
  date: '2026-12-13T05:50:39+00:00'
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
rows:
- lambda: 0.05
  theta: [1877.9329537597368, 856.2892765484139, -762.5155479960376, -404.93308523816086, 0.826327561473704, -294.1487621755514,
    830.5757538126636, 152.24462124442653, 583.13502934805, 110.47012591012754, 118.77050539868742]
  provenance:
    lambda: 0.05
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 2226890640
    worst_case_j_tot_std: 0.702468
    mean_j_tot_std: 0.211822
    evaluations: 13278
    generations: 1207
    wall_s: 589.7
    stop: time-budget
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T05:50:39+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
- lambda: 0.5
  theta: [1179.7026343075559, 743.7579115304834, -58.98769841913963, 146.33169499353244, 295.333696676571, 28.256935989697013,
    557.5174052815419, 99.54559679613885, 364.614813112923, 51.416504282511596, 87.64901074744193]
  provenance:
    lambda: 0.5
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 1550885060
    worst_case_j_tot_std: 0.779735
    mean_j_tot_std: 0.50048
    evaluations: 12365
    generations: 1124
    wall_s: 589.6
    stop: time-budget
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T05:50:39+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
- lambda: 0.95
  theta: [53.23316199588697, 20.384571673146745, -1.8214605796248293, -0.9023740260792065, -2.262565369091601, -1.946471314002006,
    -0.03500647869124857, 0.7866170584336096, 0.6812107707926606, 0.4569791871252963, 0.020186887489964493]
  provenance:
    lambda: 0.95
    seed: 1
    sample_size: 100
    optimiser: CMA-ES (cma 4.6.0, popsize 11)
    optimiser_seed: 506943652
    worst_case_j_tot_std: 0.805256
    mean_j_tot_std: 0.776831
    evaluations: 6931
    generations: 630
    wall_s: 357.3
    stop: cma:tolfun
    start: {kind: cold, from: reference law (35)-(36) projected, sigma0: 10.0}
    date: '2026-12-13T05:50:39+00:00'
    scenario:
      failed_side: starboard
      dt_s: 0.1
      horizon_s: 1600.0
      initial_radius_m: 100.0
      target: [0.0, 0.0]
      current_mps: [0.0, 0.0]
      integrator: euler
      arrival_radius_m: 3.0
