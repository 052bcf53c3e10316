# Rail deflection sampled over a window around the wheels at one telemetry sample. Published on
# <namespace>/rail_profile. Sample k lies at x = x_start + k * dx.

# Stamp (simulation time of the sample) and frame: frame_id "track" (x along the track, z up).
std_msgs/Header header
# Solver step of the sample.
uint64 step
# Position of the first sample along the track [m].
float64 x_start
# Spacing of the samples [m].
float64 dx
# Wheel positions along the track [m], one per wheel: where the wheel loads that produced this
# deflection acted (the contact of the previous step).
float64[] wheel_positions
# Rail displacement at each sample [m], positive up.
float64[] displacement
