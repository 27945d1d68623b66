# Every robot's readings at one tick in one message: the swarm fast path,
# on /kilobots/swarm_readings, for controllers that host many robots in one
# process. It carries exactly what /kilobot_<i>/light and
# /kilobot_<i>/neighbours carry for each robot i.
uint64 tick
float64[] light               # robot i's light reading at index i, in [0, 1]
uint32[] neighbour_counts     # how many distances robot i heard (at most 4)
float64[] distances_mm        # every robot's distances, robot 0's first, in [0, 100]
