# One robot's light reading for one tick, published by the simulator on
# /kilobot_<i>/light.
uint64 tick      # the tick the reading belongs to (sim time = tick * 0.1 s)
float64 light    # normalised, possibly noisy reading in [0, 1] (1 = brightest)
