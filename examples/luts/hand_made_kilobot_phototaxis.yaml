# A hand-made positive-phototaxis LUT for Kilobot motion (MODEL.md §10),
# where a motor either runs (a value of 0.5 or more) or not: stop in the
# five best situations (rows 1-5), go straight in the middling ones (rows
# 6-8), turn clockwise about the right leg in the two worst (rows 9-10).
# The noisy light reading makes a robot far from the light switch between
# going straight and turning, a random walk that stops near the light.
# Try it:
#   kilobots evaluate exp1a-kilobot --lut examples/luts/hand_made_kilobot_phototaxis.yaml --evaluations 20
rows:            # (left, right) motor values in [0, 1], row 1 first
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [1.0, 1.0]
  - [1.0, 1.0]
  - [1.0, 1.0]
  - [1.0, 0.0]
  - [1.0, 0.0]
