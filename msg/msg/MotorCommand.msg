# A controller's answer for one tick, on /kilobot_<i>/motor_cmd. The simulator
# applies it to tick `tick` only; a late command is dropped.
uint64 tick
float64 left     # left motor speed in [0, 1] of the maximum
float64 right    # right motor speed in [0, 1] of the maximum
