# Lockstep health, on /kilobots/diagnostics after each evaluation.
uint64 tick
uint32[] missed_ticks   # per robot: ticks whose command came too late (motors were zero)
