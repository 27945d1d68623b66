# The lights of the current tick, on /kilobots/lights.
uint64 tick
geometry_msgs/Point[] positions   # x, y on the floor, z the height, in m
bool[] on
