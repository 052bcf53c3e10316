# Progress of a run. Published on <namespace>/status at a fixed rate in simulation time and once
# more when the run ends.

uint8 STATE_RUNNING=0
uint8 STATE_COMPLETE=1
uint8 STATE_INTERRUPTED=2
uint8 STATE_FAILED=3

# Stamp (simulation time of the sample) and frame: frame_id "" (no geometry).
std_msgs/Header header
# Steps taken.
uint64 step
# Steps planned.
uint64 steps_planned
# Simulated time [s].
float64 simulation_time
# Wall time since the first step [s].
float64 wall_time
# Simulated time per wall time.
float64 real_time_factor
# Fraction of the run done, 0 to 1.
float64 progress
# One of the STATE_* constants.
uint8 state
