# State of every vehicle body at one telemetry sample. Published on <namespace>/vehicle_state.
# The arrays body_* have one entry per body, in the order of body_names; suspension_force has
# one entry per suspension element, in the order of suspension_names. Units SI; displacements
# are vertical, positive up, from the unloaded position.

# Stamp (simulation time of the sample) and frame: frame_id "track" (x along the track, z up).
std_msgs/Header header
# Solver step of the sample.
uint64 step
# Body names, e.g. "wheel_0", "car_body".
string[] body_names
# Displacement of each body [m].
float64[] displacement
# Velocity of each body [m/s].
float64[] velocity
# Acceleration of each body [m/s^2].
float64[] acceleration
# Suspension element names, e.g. "primary_0".
string[] suspension_names
# Force in each suspension element [N], compression positive.
float64[] suspension_force
