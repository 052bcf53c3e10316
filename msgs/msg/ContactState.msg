# Wheel-rail contact of one wheel at one telemetry sample. Published on <namespace>/contact,
# one message per wheel and sample. Units SI; z is vertical, positive up, measured from the
# unloaded rail; x is along the track from the first sleeper.

# Simulation time of the sample.
builtin_interfaces/Time stamp
# Solver step of the sample (time = step * time_step).
uint64 step
# Wheel index: 0 is the front (or only) wheel.
uint32 wheel_id
# Wheel position along the track [m].
float64 position
# Normal contact force [N], compression positive.
float64 contact_force
# Hertz compression [m]: rail_z minus wheel_z, positive in contact (force = C_H * penetration^1.5).
float64 penetration
# Rail displacement under the wheel [m], positive up.
float64 rail_z
# Wheel displacement [m], positive up.
float64 wheel_z
# True when the contact force is positive.
bool in_contact
