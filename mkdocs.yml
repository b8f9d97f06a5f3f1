site_name: auv-ftc-homing
site_description: Fault-tolerant homing controller for a MEDUSA-class AUV with one stern thruster, with a MAVLink SITL plant
docs_dir: docs
theme:
  name: readthedocs
# mkdocs build --strict turns every warning into an error; these make a broken link, a missing
# anchor or a page left out of the nav a warning.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
nav:
  - Home: index.md
  - The model: model.md
  - Coefficient tables: coefficients.md
  - The controller: controller.md
  - Parameters: parameters.md
  - Configuration and deployment: configuration.md
  - SITL and ground stations: sitl.md
  - Evaluation: evaluation.md
  - The battery policy: battery-policy.md
  - Avoidance: avoidance.md
  - The design tool: design.md
  - Results:
      - Overview: results/index.md
      - "Tables 2–4": results/reproduction.md
      - Table 6 (DSOR): results/table6.md
      - The sea world: results/sea-world.md
      - The pickup grid: results/pickup-grid.md
      - Energy and hold: results/energy-sweep.md
      - Predictions and envelope: results/predictions.md
      - Designed tables vs Table B.8: results/design-acceptance.md
      - The λ sweep: results/lambda-sweep.md
      - The MPC baseline (Table 4): results/table4-mpc.md
      - The extended law: results/extended-law.md
      - Avoidance study: results/avoidance.md
  - Reliability: reliability.md
  - Performance: performance.md
  - Development: development.md
