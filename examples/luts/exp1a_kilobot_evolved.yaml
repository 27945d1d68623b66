# The fittest individual of trial 0's final generation of
#   kilobots evolve exp1a-kilobot --out results/kb
# (CMA-ES with clonal evaluation under Kilobot motion, MODEL.md §10; setting
# NDM, 5 trials x 160 generations, master seed 1), fitness 944.7; the run is
# docs/reality-gap/exp1a-kilobot-seed1/ (populations/NDM_trial00.json).
# Under Kilobot motion a motor runs at 0.5 or more.
# Try it:
#   kilobots evaluate exp1a-kilobot --lut examples/luts/exp1a_kilobot_evolved.yaml --evaluations 20
rows:            # (left, right) motor values in [0, 1], row 1 first
  - [0.4127045577335062, 0.6963067814235375]
  - [0.24058869086054002, 0.16087581266624332]
  - [0.28721604784892546, 0.30910803360693084]
  - [0.18373750162928076, 0.17129730472552046]
  - [0.27309875320660676, 0.18264711154768082]
  - [0.7658352061625655, 0.7601473216052061]
  - [0.7423436097556865, 0.6263983642241313]
  - [0.6543508322529803, 0.7769886865783946]
  - [0.7555096137125458, 0.3300564299302697]
  - [0.3418546626988258, 0.26545303576198087]
