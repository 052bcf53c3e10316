# Wheel-rail contact of one wheel at one telemetry sample. Published on <namespace>/contact,
# one message per wheel and sample. Units SI; z is vertical, positive up, measured from the
# unloaded rail; x is along the track from the first sleeper.

# Stamp (simulation time of the sample) and frame: frame_id "track" (x along the track, z up).
std_msgs/Header header
# Solver step of the sample (time = step * time_step).
uint64 step
# Wheel index: 0 is the front (or only) wheel.
uint32 wheel_id
# Wheel position along the track [m].
float64 position
# Normal contact force [N], compression positive.
float64 contact_force
# Penetration [m]. Beam track: the Hertz compression rail_z minus wheel_z, positive in contact
# (force = C_H * penetration^1.5). Plane track: the largest penetration a tread node keeps
# after the kinematic contact correction (>= 0, below 1e-11).
float64 penetration
# Rail displacement under the wheel [m], positive up.
float64 rail_z
# Wheel displacement [m], positive up.
float64 wheel_z
# True when the contact force is positive.
bool in_contact
# Tangential (longitudinal) contact force [N]: the force the wheel exerts on the rail along +x
# (increasing track position). Plane track only; NaN on the beam track (vertical point contact).
float64 tangential_force
# Contact length [m]: first to last loaded tread node plus one node spacing, 0 out of contact.
# Plane track only; NaN on the beam track (point Hertz spring, no contact geometry).
float64 contact_length
# Peak contact pressure [Pa]: largest nodal normal force over (node spacing x contact
# thickness), 0 out of contact. Plane track only; NaN on the beam track.
float64 peak_pressure
