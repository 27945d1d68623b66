# Resolved config of this run (config hash aaa817389b2a620b); re-run with
#   kilobots evolve results/full/exp2b-evolved-blind/config.yaml
name: exp2b-evolved
description: positive phototaxis, moving light, CMA-ES with clonal evaluation scored over the last fifth (beyond the paper)
task: positive
settings:
- BDM
trials: 3
generations: 300
seed: 1
distance_aggregate: auto
alone: worst
negative_light: inverse
evaluation: clonal
optimizer: cmaes
evaluations_per_generation: 1
snapshot_ticks:
- 0
- 2500
- 5000
- 7500
- 10000
sim:
  arena:
    size_m: 1.0
  robots:
    count: 50
    radius_m: 0.0165
    mass_kg: 0.01
    wheelbase_m: 0.025
    max_speed_m_s: 0.01
  tick_s: 0.1
  ticks: 10000
  light:
    height_m: 0.1
    intensity: 1.0
    orientation_factor: false
    sensor_angle_deg: 100.0
  scenario:
    kind: moving
    from:
    - 0.45
    - -0.45
    to:
    - -0.45
    - 0.45
  noise:
    light_probability: 0.2
    light_amplitude: 1.0
    distance_sigma_mm: 1.0
  comm:
    range_mm: 100.0
    max_messages: 4
    conflicts: false
    drop_probability: 0.0
  physics:
    backend: kinematic
    substeps: 1
    solver_iterations: 2
metrics:
  near_light_m: 0.2
  far_light_m: 0.4
  cluster_link_m: 0.1
fitness:
  max_k: 20.0
  alpha: 3.0
  scored_share: 0.2
ga:
  elites: 1
  tournament_size: 2
  crossover_rate: 0.3
  mutation_rate: 0.02
