# The commands of the robots one controller host drives, for one tick, on
# /kilobots/swarm_commands (the swarm fast path). The simulator applies
# them to tick `tick` only, as if each came on /kilobot_<i>/motor_cmd.
uint64 tick
uint32[] robots   # robot indices, each at most once
float64[] left    # left motor speed of robots[k], in [0, 1] of the maximum
float64[] right   # right motor speed of robots[k], in [0, 1] of the maximum
