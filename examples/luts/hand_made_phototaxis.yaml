# The hand-made positive-phototaxis LUT of MODEL.md §10: stop in the five
# best situations (rows 1-5), drive in wide arcs otherwise (rows 6-10). Given
# to every robot in exp1a with setting ND it gathers most of the swarm within
# 0.2 m of the light (tests/hand_made_lut.rs). Try it:
#   kilobots evaluate exp1a --setting ND --lut examples/luts/hand_made_phototaxis.yaml --render hand_made.gif
rows:            # (left, right) motor speeds in [0, 1], row 1 first
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 0.0]
  - [1.0, 0.9]
  - [1.0, 0.9]
  - [1.0, 0.9]
  - [1.0, 0.9]
  - [1.0, 0.9]
