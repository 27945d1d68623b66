# A simulator worker announcing itself, once a second, on /kilobots/workers.
# A GA that dispatches evaluations (ga_node --workers, kilobots evolve
# --simulators N) sends work to every worker it hears whose fingerprint is
# its own, at the worker's namespace: <namespace>/kilobots/evaluate and
# <namespace>/kilobot_<i>/set_lut.
string namespace     # e.g. /sim_3; empty for a simulator with bare names
string fingerprint   # the configuration it simulates (experiment, setting, flags)
uint32 robots        # how many robots its swarm has
uint64 evaluations   # evaluations it has answered since it started
bool busy            # whether it is running an evaluation now
