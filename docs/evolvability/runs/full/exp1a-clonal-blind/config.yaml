# Resolved config of this run (config hash 6241f7bf1013f626); re-run with
#   kilobots evolve results/full/exp1a-clonal-blind/config.yaml
name: exp1a
description: positive phototaxis, one static light at the centre
task: positive
settings:
- BDM
trials: 5
generations: 60
seed: 1
distance_aggregate: auto
alone: worst
negative_light: inverse
evaluation: clonal
optimizer: ga
evaluations_per_generation: 1
snapshot_ticks:
- 0
- 5000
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
  ticks: 5000
  light:
    height_m: 0.1
    intensity: 1.0
    orientation_factor: false
    sensor_angle_deg: 100.0
  scenario:
    kind: centre
    light:
    - 0.0
    - 0.0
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
  scored_share: 1.0
ga:
  elites: 1
  tournament_size: 2
  crossover_rate: 0.3
  mutation_rate: 0.02
