# Exp 2a with CMA-ES and clonal evaluation at three times the budget, the
# setup that gathered the swarm best at the remaining light in
# docs/evolvability: every individual is scored in a swarm of 50 copies of
# itself, and CMA-ES (lambda = 50 candidates a generation) breeds in place
# of the paper's GA. 50 evaluations per generation: 300 generations are
# 3.75e9 robot-ticks a trial. Otherwise the defaults of MODEL.md, setting NDM.
name: exp2a-evolved
description: positive phototaxis, two corner lights, the top-left one off at tick 2000, CMA-ES with clonal evaluation (beyond the paper)
task: positive            # positive (posP, eq. 2) or negative (negP, eq. 3)
settings: [NDM]           # run by default; O/N/B + optional D + optional M
trials: 3                 # independent evolutionary runs per setting
generations: 300          # generations per run
seed: 1                   # master seed; trial t uses the same seed in every setting
distance_aggregate: auto  # auto (D letter decides: mean with D, sum without) | sum | mean
alone: worst              # lone robot's distance term: worst (MODEL.md §5: 400 sum, 100 mean) | range (100 both)
negative_light: inverse   # negP light term: inverse (paper: 1 / max(light_term, 0.01)) | linear (the reading: r with O, 100 r with N)
evaluation: clonal        # heterogeneous (paper: robot i runs individual i) | clonal (MODEL.md §10)
optimizer: cmaes          # ga (the paper's GA, MODEL.md §7) | cmaes (CMA-ES) | es ((mu/mu, lambda)-ES); cmaes and es ignore the ga section and M
evaluations_per_generation: 1  # placements per generation, fitness averaged (MODEL.md §10)
snapshot_ticks: [0, 2000, 5000]  # arena snapshots of a final-generation evaluation (figures)

sim:
  arena:
    size_m: 1.0           # side of the square walled arena, centred on (0, 0)
  robots:
    count: 50             # robots = GA population; robot i runs individual i
    radius_m: 0.0165      # Kilobot body radius
    mass_kg: 0.01         # Kilobot mass
    wheelbase_m: 0.025    # distance between the two legs
    max_speed_m_s: 0.01   # wheel speed at motor value 1 (paper: 0-1 cm/s)
  tick_s: 0.1             # control period: 10 ticks per second
  ticks: 5000             # ticks per evaluation (500 s)
  light:
    height_m: 0.1         # light height above the floor
    intensity: 1.0        # I in L = 1024 * sum exp(-2 d / I)
    orientation_factor: false  # true: ARGoS's (1 - dtheta/pi) factor
    sensor_angle_deg: 100.0    # sensor direction from the heading (orientation factor only)
  scenario:
    kind: two_corners_one_off  # centre | two_corners_one_off | moving
    lights: [[-0.45, 0.45], [0.45, -0.45]]  # top left, bottom right (x, y) in m
    off_light: 0          # which light switches off (0: top left)
    off_tick: 2000        # first tick at which it is off
  noise:
    light_probability: 0.2     # share of light readings that get uniform noise
    light_amplitude: 1.0       # that noise is U(-a, a) on the [0, 1] reading, then clamped
    distance_sigma_mm: 1.0     # Gaussian noise on each neighbour distance
  comm:
    range_mm: 100.0       # infrared communication range, centre to centre
    max_messages: 4       # messages heard per tick, nearest first (Kilobot: 4)
    conflicts: false      # ARGoS conflict model; off (MODEL.md §4 explains)
    drop_probability: 0.0 # independent loss of each received message
  physics:
    backend: kinematic    # kinematic (push-apart, fast) | rapier2d (rigid bodies); they agree, see BENCHMARKS.md
    substeps: 1           # physics steps per control tick
    solver_iterations: 2  # rapier2d: solver iterations per step (its default is 4); kinematic: push-apart passes

metrics:
  near_light_m: 0.2       # positive phototaxis: robot within this of the nearest light that is on
  far_light_m: 0.4        # negative phototaxis: robot farther than this from it
  cluster_link_m: 0.1     # robots this close (centres) are in one cluster, transitively

fitness:
  max_k: 20.0             # P(k) = max_k * k^-alpha, the local performance of row k
  alpha: 3.0
  scored_share: 1.0       # share of the last ticks whose rows are scored: 1 (MODEL.md §6, every tick) or less (beyond the paper)

ga:
  elites: 1               # best individuals copied unchanged
  tournament_size: 2      # binary tournament; parents A != B
  crossover_rate: 0.3     # probability of a single-point crossover per child
  mutation_rate: 0.02     # per-gene redraw probability, settings with M only
