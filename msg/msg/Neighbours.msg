# The neighbour distances one robot heard in one tick (at most 4, nearest
# first after losses), published by the simulator on /kilobot_<i>/neighbours.
uint64 tick
float64[] distances_mm   # centre-to-centre distances in mm, with noise, in [0, 100]
