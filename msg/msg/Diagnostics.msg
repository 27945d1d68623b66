# Lockstep health, on /kilobots/diagnostics after each evaluation: the
# samples the simulator dropped since it started, per topic and reason
# ("malformed sample", "out-of-range command", ...), so that a hostile or
# broken peer is seen, not guessed. In a secured graph two more rows count
# what DDS Security refused in the simulator's process, topic
# "(DDS Security)": "participants refused" and "submessages rejected".
uint64 tick
string[] dropped_topics
string[] dropped_reasons
uint64[] dropped_counts
