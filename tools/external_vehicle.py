#!/usr/bin/env python3
"""An external single-wheel vehicle for railvib, coupled over iceoryx2 shared memory.

It plays the vehicle side of the step protocol (msgs/PROTOCOL.md) against a railvib track
started with ``--vehicle external --run-id R``, and integrates the same model as railvib's own
vehicle (src/vehicle/single_wheel.rs: wheel mass, primary spring and dashpot, sprung mass with a
dead force) with the same central-difference scheme in the same floating-point operation order,
so the contact force is bit-identical to a railvib run with its own vehicle. It speaks protocol
version 3: both interface kinds (``coupling.interface``: "axle", the default, and "contact") and
any communication step (``coupling.communication_step``, default 0: one exchange per solver
step), mirroring src/coupling/vehicle_node.rs.

Usage::

    python tools/external_vehicle.py --config CASE.toml --run-id R \\
        [--set KEY=VALUE ...] [--wait busy|event|hybrid] [--spin-time S] \\
        [--connect-timeout S] [--peer-timeout S] [--csv OUT.csv [--csv-every-step]] [--quiet]

The config is a railvib case file (TOML, as ``railvib run`` takes, or the resolved config that
``railvib config`` prints); missing keys take railvib's defaults, unknown keys in ``vehicle``,
``motion`` and ``integration`` are errors (other sections are left to railvib, which reads the
same file), and ``--set`` overrides work as in railvib. The vehicle reads the sections ``vehicle``, ``motion``,
``integration`` (gravity), ``track.support`` (for the default start position), ``output``
(``timeseries_rate``, for the CSV) and ``coupling`` (``communication_step`` and ``interface``,
which go into the hello and must equal the track's; ``wait``, ``spin_time``, ``peer_timeout``,
``connect_timeout``: the defaults of the options of the same names). The track takes Δt, the
sub-steps per exchange and the number of exchanges from its own copy of the config; the vehicle
adopts them from the welcome and chooses its own steps per exchange (as railvib's vehicle:
⌈H/Δt_v⌉ steps of its stable step × ``integration.safety_factor``, one step of Δt when the
exchange is the solver step).

``--csv`` writes the file railvib's own vehicle writes as ``vehicle.csv``, byte for byte:
one row per recorded exchange k, in Rust's ``{:.9e}`` format, with the header
``time [s],wheel_z [m],sprung_mass_z [m],primary_force [N],contact_force [N]``: the state at the
start of the last interval integrated (its time in the first column; "contact": T_k, "axle":
T_{k+1}, one ahead), the primary force (positive in compression) from that state, and the last
interface force received. Rows are sampled as railvib samples its CSVs (the exchange
nearest to each k/output.timeseries_rate, every exchange when timeseries_rate*H >= 1, H the
communication step), or written for every exchange with ``--csv-every-step``. After an error or an
interruption the file holds the exchanges done.

Exit status: 0 finished (the track confirmed the finish), 1 run error (refusal, protocol error,
timeout, peer abort, interruption or death of the track), 2 usage or config error, 130
interrupted by SIGINT/SIGTERM (the track is told with a Control "interrupted").

Needs Python >= 3.11 (tomllib) and the iceoryx2 binding (tools/requirements.txt; make the venv
with tools/python_env.sh). The node uses iceoryx2's built-in default config, as railvib does (no
config file is read), and logs errors only unless IOX2_LOG_LEVEL says otherwise.
"""

import argparse
import ctypes
import math
import os
import signal
import sys
import time

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    sys.exit("external_vehicle.py needs Python >= 3.11 (tomllib)")

sys.dont_write_bytecode = True  # no tools/__pycache__ in the work tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import railvib_protocol as rp  # noqa: E402

TOOL_VERSION = "1"
MODEL_ID = f"railvib-py {TOOL_VERSION} single_wheel"
NODE_NAME = "py-vehicle"
HELLO_INTERVAL = 0.1  # s, resend period of the hello until the welcome arrives
CHECK_INTERVAL = 0.1  # s, silence after which the interrupt flag and the track's node are checked
WS_LEAF = "wheel_state" + rp.STEP_SERVICE_SUFFIX  # the per-exchange services of protocol 3
FORCE_LEAF = "interface_force" + rp.STEP_SERVICE_SUFFIX

EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class UsageError(Exception):
    """Bad command line or config (exit 2)."""


class RunError(Exception):
    """The run failed on this side (exit 1); the track is told with a Control abort."""


class PeerStopped(Exception):
    """The track stopped, refused or vanished (exit 1); nothing is sent back."""


class Interrupted(Exception):
    """SIGINT/SIGTERM (exit 130); the track is told with a Control interrupted."""


# --------------------------------------------------------------------------------------------
# Configuration: the parts of railvib's RunConfig this vehicle uses, with railvib's defaults
# (src/config/mod.rs Default impls).

# section -> {key: default}; None means "absent" (Rust Option::None).
DEFAULTS = {
    "vehicle": {
        "model": "single_wheel",
        "wheel_mass": 561.0,
        "primary_stiffness": 6.65e5,
        "primary_damping": 1.5e4,
        "sprung_mass": 1.0e4,
        "dead_force": 1.0e5,
    },
    "motion": {"profile": "study", "speed": 21.0, "ramp_time": 0.2, "end_time": 0.3, "start_x": None},
    "integration": {
        "scheme": "central_difference",
        "safety_factor": 0.9,
        "time_step": None,
        "gravity": False,
        "gravity_acceleration": 9.81,
        "threads": 2,
    },
    "track.support": {
        "sleeper_spacing": 0.7,
        "bays": 69,
        "overhang": 0.0,
        "pad_stiffness": 2.0e8,
        "pad_damping": 4.8e4,
        "sleeper_mass": 150.0,
        "ballast_stiffness": 4.0e7,
        "ballast_damping": 4.3e4,
    },
    "output": {"timeseries_rate": 20000.0, "spectrum_max_frequency": 10000.0, "plots": True},
    "coupling": {
        "transport": "processes",
        "wait": "hybrid",
        "spin_time": 2e-4,
        "peer_timeout": 10.0,
        "connect_timeout": 60.0,
        "track_threads": 1,
        "communication_step": 1e-4,
        "interface": "axle",
    },
}
# Sections whose unknown keys are errors here, as in railvib (the vehicle's own); in the others
# this tool reads only the keys above and leaves the rest to railvib, which reads the same file.
STRICT = {"vehicle", "motion", "integration"}


def _toml_value(raw: str):
    """A --set value: TOML if it parses, else the raw text as a string (as railvib does)."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _apply_override(table: dict, text: str) -> None:
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep:
        raise UsageError(f"--set {text!r}: expected key=value, e.g. motion.speed=42")
    if not key:
        raise UsageError(f"--set {text!r}: empty key")
    parts = key.split(".")
    if any(not p for p in parts):
        raise UsageError(f"--set {text!r}: empty segment in key `{key}`")
    cur = table
    for p in parts[:-1]:
        nxt = cur.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise UsageError(f"--set {text!r}: `{p}` in `{key}` is a value, not a section")
        cur = nxt
    cur[parts[-1]] = _toml_value(raw.strip())


def _section(doc: dict, name: str) -> dict:
    cur = doc
    for part in name.split("."):
        cur = cur.get(part, {})
        if not isinstance(cur, dict):
            raise UsageError(f"config: `{name}` must be a table")
    return cur


def _number(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise UsageError(f"config: {name} = {v!r} must be a number")
    return float(v)


def load_config(path: str, overrides) -> dict:
    """The resolved sections this vehicle reads: {section: {key: value}}, railvib's defaults for
    missing keys. Raises UsageError like railvib's parser and range checks."""
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except OSError as e:
        raise UsageError(f"cannot read config {path}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"config {path}: {e}") from None
    for text in overrides:
        _apply_override(doc, text)
    cfg = {}
    for sec, defaults in DEFAULTS.items():
        given = _section(doc, sec)
        # Sub-tables of a section are sections of their own (e.g. vehicle.bogie, which railvib
        # validates and this single-wheel tool does not use).
        unknown = {k for k, v in given.items() if not isinstance(v, dict)} - set(defaults)
        if unknown and sec in STRICT:
            raise UsageError(f"config {path}: unknown key(s) {sec}.{(', ' + sec + '.').join(sorted(unknown))}")
        vals = dict(defaults)
        vals.update({k: v for k, v in given.items() if k in defaults})
        for k, d in defaults.items():
            v = vals[k]
            if v is None:
                continue
            full = f"{sec}.{k}"
            if isinstance(d, bool):
                if not isinstance(v, bool):
                    raise UsageError(f"config: {full} = {v!r} must be true or false")
            elif isinstance(d, int):
                if isinstance(v, bool) or not isinstance(v, int):
                    raise UsageError(f"config: {full} = {v!r} must be an integer")
            elif isinstance(d, str):
                if not isinstance(v, str):
                    raise UsageError(f"config: {full} = {v!r} must be a string")
            else:  # float or Option<f64>
                vals[k] = _number(full, v)
        cfg[sec] = vals
    validate(cfg)
    return cfg


def _positive(name, v):
    if not (math.isfinite(v) and v > 0.0):
        raise UsageError(f"config: {name} = {v} is out of range: a finite value > 0")


def _non_negative(name, v):
    if not (math.isfinite(v) and v >= 0.0):
        raise UsageError(f"config: {name} = {v} is out of range: a finite value >= 0")


def validate(cfg: dict) -> None:
    """railvib's range checks of the fields this vehicle uses (src/config/validate.rs)."""
    v, m, i, s, o, c = (cfg[k] for k in ("vehicle", "motion", "integration", "track.support", "output", "coupling"))
    if v["model"] != "single_wheel":
        raise UsageError(f"config: vehicle.model = {v['model']!r}: this tool models \"single_wheel\" only")
    _positive("vehicle.wheel_mass", v["wheel_mass"])
    _positive("vehicle.primary_stiffness", v["primary_stiffness"])
    _non_negative("vehicle.primary_damping", v["primary_damping"])
    _positive("vehicle.sprung_mass", v["sprung_mass"])
    _non_negative("vehicle.dead_force", v["dead_force"])
    if m["profile"] not in ("study", "constant"):
        raise UsageError(f"config: motion.profile = {m['profile']!r}: \"study\" or \"constant\"")
    _positive("motion.end_time", m["end_time"])
    _non_negative("motion.speed", m["speed"])
    if m["profile"] == "study":
        _positive("motion.speed", m["speed"])
        if not (math.isfinite(m["ramp_time"]) and 0.0 < m["ramp_time"] < m["end_time"]):
            raise UsageError(f"config: motion.ramp_time = {m['ramp_time']} is out of range: (0, motion.end_time = {m['end_time']})")
    sf = i["safety_factor"]
    if not (math.isfinite(sf) and 0.0 < sf <= 1.0):
        raise UsageError(f"config: integration.safety_factor = {sf} is out of range: (0, 1]")
    _positive("track.support.sleeper_spacing", s["sleeper_spacing"])
    _positive("integration.gravity_acceleration", i["gravity_acceleration"])
    _positive("output.timeseries_rate", o["timeseries_rate"])
    if c["wait"] not in rp.WAIT_CODES:
        raise UsageError(f"config: coupling.wait = {c['wait']!r}: \"busy\", \"event\" or \"hybrid\"")
    if not (math.isfinite(c["spin_time"]) and 0.0 <= c["spin_time"] <= 0.1):
        raise UsageError(f"config: coupling.spin_time = {c['spin_time']} is out of range: [0, 0.1] s")
    for k in ("peer_timeout", "connect_timeout"):
        if not (math.isfinite(c[k]) and 0.1 <= c[k] <= 3600.0):
            raise UsageError(f"config: coupling.{k} = {c[k]} is out of range: [0.1, 3600] s")
    # src/config/validate/coupling.rs
    h = c["communication_step"]
    if not (math.isfinite(h) and h >= 0.0):
        raise UsageError(f"config: coupling.communication_step = {h} is out of range: 0 (the solver step) or a positive time in s")
    ns = h * 1e9
    if ns > 4294967295.0 or abs(ns - round_half_away(ns)) > 1e-6 * max(ns, 1.0):
        raise UsageError(
            f"config: coupling.communication_step = {h} is out of range: a whole number of nanoseconds "
            "up to 4.29 s (the handshake carries it in ns)"
        )
    if c["interface"] not in rp.INTERFACE_KINDS:
        raise UsageError(f"config: coupling.interface = {c['interface']!r}: \"contact\" or \"axle\"")


def round_half_away(x: float) -> float:
    """Rust's f64::round (halves away from zero); Python's round() rounds halves to even."""
    if not math.isfinite(x):
        return x
    a = abs(x)
    f = math.floor(a)
    r = f + 1.0 if a - f >= 0.5 else f
    return math.copysign(r, x)


# --------------------------------------------------------------------------------------------
# The model. Every expression keeps the operand order of the Rust code it mirrors: Python floats
# are IEEE doubles, Python contracts nothing into FMAs, and neither does rustc by default.


class Motion:
    """src/config/motion.rs."""

    def __init__(self, motion: dict, start_x: float):
        self.start_x = start_x
        self.speed = motion["speed"]
        self.ramp_time = motion["ramp_time"] if motion["profile"] == "study" else 0.0

    def position(self, t: float) -> float:
        if t < self.ramp_time:
            return self.start_x + 0.5 * self.speed / self.ramp_time * t * t
        return self.start_x + 0.5 * self.speed * self.ramp_time + self.speed * (t - self.ramp_time)

    def velocity(self, t: float) -> float:
        if t < self.ramp_time:
            return self.speed * t / self.ramp_time
        return self.speed

    def acceleration(self, t: float) -> float:
        if t < self.ramp_time:
            return self.speed / self.ramp_time
        return 0.0


def start_x(cfg: dict) -> float:
    """RunConfig::start_x(): motion.start_x, or the sleeper that centres the path."""
    m = cfg["motion"]
    if m["start_x"] is not None:
        return m["start_x"]
    d = cfg["track.support"]["sleeper_spacing"]
    length = float(cfg["track.support"]["bays"]) * d
    path = Motion(m, 0.0).position(m["end_time"])
    ideal = 0.5 * (length - path)
    sleeper = max(round_half_away(ideal / d), 0.0)
    return sleeper * d


def gravity(cfg: dict) -> float:
    """RunConfig::gravity()."""
    i = cfg["integration"]
    return i["gravity_acceleration"] if i["gravity"] else 0.0


class SingleWheel:
    """src/vehicle/single_wheel.rs: DOFs [z_w, z_c], z up."""

    def __init__(self, vehicle: dict, g: float):
        self.m0 = vehicle["wheel_mass"]
        self.m1 = vehicle["sprung_mass"]
        self.k1 = vehicle["primary_stiffness"]
        self.c1 = vehicle["primary_damping"]
        self.dead_force = vehicle["dead_force"]
        self.g = g

    def static_wheel_load(self) -> float:
        return self.dead_force + (self.m0 + self.m1) * self.g

    def static_state(self, z_contact: float):
        body_load = self.dead_force + self.m1 * self.g
        return [z_contact, z_contact - body_load / self.k1]

    def max_eigenvalue(self) -> float:
        return self.k1 * (1.0 / self.m0 + 1.0 / self.m1)

    def dt_limit(self) -> float:
        """critical_step(max_eigenvalue_bound()) of src/integrate/stability.rs."""
        return 2.0 / math.sqrt(self.max_eigenvalue())


def communication_step_ns(h: float) -> int:
    """src/coupling/exchange.rs communication_step_ns: ``(h * 1e9).round() as u32``."""
    ns = round_half_away(h * 1e9)
    if ns != ns:
        return 0
    return int(min(max(ns, 0.0), 4294967295.0))


def vehicle_substeps(substeps: int, dt: float, dt_vehicle: float) -> int:
    """src/coupling/exchange.rs vehicle_substeps: the vehicle's steps per exchange for a track
    plan of ``substeps`` x ``dt`` and the vehicle's own stable step ``dt_vehicle`` [s]."""
    if substeps <= 1 or not (math.isfinite(dt_vehicle) and dt_vehicle > 0.0):
        return max(substeps, 1)
    h = float(substeps) * dt
    n = h / dt_vehicle * (1.0 - 1e-12)
    if n >= 1e9:
        return 1000000000
    return max(math.ceil(n), 1)


class VehicleNode:
    """src/coupling/vehicle_node.rs: hello(), start(), message(), integrate_interval(),
    advance(), record_time() and signals_into() for the single wheel."""

    def __init__(self, cfg: dict):
        self.vehicle = SingleWheel(cfg["vehicle"], gravity(cfg))
        self.motion = Motion(cfg["motion"], start_x(cfg))
        coupling = cfg["coupling"]
        self.interface = rp.INTERFACE_KINDS[coupling["interface"]]
        self.communication_step_ns = communication_step_ns(coupling["communication_step"])
        self.safety_factor = cfg["integration"]["safety_factor"]
        self.dt = 0.0  # the track's solver step (welcome) [s]
        self.track_substeps = 1  # m
        self.substeps = 1  # s, the vehicle's steps per exchange
        self.h = 0.0  # communication step H = m*dt [s]
        self.dt_v = 0.0  # the vehicle's step [s]
        self.n_steps = 0  # exchanges
        self.step = 0  # exchanges completed
        self.u = [0.0, 0.0]  # displacements at the current time [m]
        self.v = [0.0, 0.0]  # velocities half a vehicle step before it [m/s]
        self.before_u = [0.0, 0.0]  # u and v at the start of the last interval integrated
        self.before_v = [0.0, 0.0]
        self.before_time = 0.0
        self.shown_u, self.shown_v, self.shown_time = [0.0, 0.0], [0.0, 0.0], 0.0  # axle: T_k
        self.last_force = 0.0  # the last interface force received [N]
        self.body = (0.0, 0.0)  # axle: the interface body from the track, (z, vz)
        self.outgoing = []  # messages to send, oldest first (axle: one ahead)

    def hello(self, wait_code: int) -> rp.VehicleHello:
        h = rp.VehicleHello()
        h.protocol_version = rp.PROTOCOL_VERSION
        h.interface_kind = self.interface
        h.n_wheels = 1
        h.wait_strategy = wait_code
        h.wheel_state_size = ctypes.sizeof(rp.WheelState)
        h.interface_force_size = ctypes.sizeof(rp.InterfaceForce)
        h.control_size = ctypes.sizeof(rp.Control)
        h.communication_step_ns = self.communication_step_ns
        h.dt_limit = self.vehicle.dt_limit()
        h.interface_mass[0] = self.vehicle.m0
        h.static_load[0] = self.vehicle.static_wheel_load()
        h.start_x[0] = self.motion.position(0.0)
        h.model_id = rp.text_field(MODEL_ID, rp.TEXT_LEN)
        return h

    def start(self, w: rp.TrackWelcome) -> None:
        if w.accepted != 1:
            raise PeerStopped(f"the track refused this vehicle: {rp.field_text(w.reason) or '(no reason given)'}")
        if w.protocol_version != rp.PROTOCOL_VERSION:
            raise RunError(f"track speaks protocol {w.protocol_version} (vehicle {rp.PROTOCOL_VERSION})")
        if w.interface_force_size != ctypes.sizeof(rp.InterfaceForce):
            raise RunError(
                f"InterfaceForce is {w.interface_force_size} bytes on the track, "
                f"{ctypes.sizeof(rp.InterfaceForce)} on the vehicle"
            )
        if w.n_wheels != 1:
            raise RunError(f"the track answered for {w.n_wheels} wheels, the vehicle has 1")
        if not (math.isfinite(w.dt) and w.dt > 0.0):
            raise RunError(f"the track sent the time step {w.dt!r}")
        m = max(w.substeps, 1)
        own = self.vehicle.dt_limit() * self.safety_factor
        # contact: the track's own step (the half-step velocity sent is the one the track's
        # predictor starts from); axle: the vehicle's own stable step (vehicle_node.rs start()).
        s = m if self.interface == rp.INTERFACE_CONTACT else vehicle_substeps(m, w.dt, own)
        self.dt = w.dt
        self.track_substeps = m
        self.substeps = s
        self.h = float(m) * w.dt
        self.dt_v = w.dt if s == 1 and m == 1 else self.h / float(s)
        self.n_steps = w.n_steps
        self.u = list(self.vehicle.static_state(w.static_z[0]))
        self.v = [0.0, 0.0]
        self.before_u = list(self.u)
        self.before_v = [0.0, 0.0]
        self.before_time = 0.0
        self.step = 0
        self.last_force = self.vehicle.static_wheel_load()
        self.outgoing = []
        if self.n_steps == 0:
            return
        self.outgoing.append(self.message(0))
        if self.interface == rp.INTERFACE_AXLE:
            self.body = (w.static_z[0], 0.0)
            self.integrate_interval(0)
            if self.n_steps > 1:
                self.outgoing.append(self.message(1))

    def message(self, k: int) -> rp.WheelState:
        """The WheelState of exchange k from the current state (at T_k = k*H)."""
        veh, motion = self.vehicle, self.motion
        t = k * self.h
        ws = rp.WheelState()
        ws.step = k
        ws.time = t
        ws.n_wheels = 1
        ws.speed = motion.velocity(t)
        ws.acceleration = motion.acceleration(t)
        x = motion.position(t)
        u0, u1 = self.u
        v0, v1 = self.v
        # external_forces(contact = 0) - internal_force, wheel row
        s_int = veh.k1 * (u0 - u1) + veh.c1 * (v0 - v1)
        ws.x[0] = x + 0.0
        ws.z[0] = u0
        ws.vz[0] = v0
        ws.applied_force[0] = (0.0 - veh.m0 * veh.g) - s_int
        # The diagonal of K and C at the wheel DOF: k_b = -dF/dz_b, c_b = -dF/dvz_b.
        ws.applied_stiffness[0] = veh.k1
        ws.applied_damping[0] = veh.c1
        return ws

    def mark_before(self, k: int) -> None:
        """mark_before(): the state at T_k the signals report ("axle": the body at the state
        the track returned)."""
        if self.interface == rp.INTERFACE_AXLE:
            self.u[0], self.v[0] = self.body
        self.before_u = list(self.u)
        self.before_v = list(self.v)
        self.before_time = k * self.h

    def integrate_interval(self, k: int) -> None:
        """Exchange interval k: s steps of dt_v under the last force held ("contact"), or with
        the interface body prescribed on the line z + vz*tau ("axle")."""
        veh = self.vehicle
        self.mark_before(k)
        axle = self.interface == rp.INTERFACE_AXLE
        dt = self.dt_v
        k1, c1 = veh.k1, veh.c1
        dtm0, dtm1 = dt / veh.m0, dt / veh.m1
        # external_forces(last_force), once before the steps
        fe0 = self.last_force - veh.m0 * veh.g
        fe1 = -veh.dead_force - veh.m1 * veh.g
        u0, u1 = self.u
        v0, v1 = self.v
        z, vz = self.body
        for j in range(self.substeps):
            if axle:
                u0 = z + vz * (float(j) * dt)
                v0 = vz
            s_int = k1 * (u0 - u1) + c1 * (v0 - v1)
            v0 += dtm0 * (fe0 - s_int)
            u0 += dt * v0
            v1 += dtm1 * (fe1 - -s_int)
            u1 += dt * v1
        if axle:
            u0 = z + vz * self.h
            v0 = vz
        self.u = [u0, u1]
        self.v = [v0, v1]

    def advance(self, f_step: int, force: float, z_body: float, vz_body: float) -> None:
        """Takes the answer of the current exchange and advances (queues what is due)."""
        if f_step != self.step:
            raise RunError(f"step mismatch: expected the interface force of exchange {self.step}, got exchange {f_step}")
        self.last_force = force
        if self.interface == rp.INTERFACE_CONTACT:
            self.integrate_interval(self.step)
            self.step += 1
            if self.step < self.n_steps:
                self.outgoing.append(self.message(self.step))
        else:
            # The signals of exchange k report T_k: the state before this answer's interval.
            self.shown_u, self.shown_v, self.shown_time = list(self.before_u), list(self.before_v), self.before_time
            self.body = (z_body, vz_body)
            self.step += 1
            if self.step >= self.n_steps:
                self.mark_before(self.step)
            else:
                self.integrate_interval(self.step)
                if self.step + 1 < self.n_steps:
                    self.outgoing.append(self.message(self.step + 1))

    def csv_row(self) -> str:
        """signals_into() at record_time(): the state at T_k of the last answer (contact: the
        start of the last interval integrated; axle: the one before, as the vehicle runs one
        ahead) and the last force received, as a vehicle.csv row."""
        veh = self.vehicle
        if self.interface == rp.INTERFACE_CONTACT:
            (u0, u1), (v0, v1), t = self.before_u, self.before_v, self.before_time
        else:
            (u0, u1), (v0, v1), t = self.shown_u, self.shown_v, self.shown_time
        primary = -(veh.k1 * (u1 - u0) + veh.c1 * (v1 - v0))
        return f"{fmt_e9(t)},{fmt_e9(u0)},{fmt_e9(u1)},{fmt_e9(primary)},{fmt_e9(self.last_force)}\n"


# --------------------------------------------------------------------------------------------
# Transport.


class Transport:
    """The vehicle's ports on the services of run ``run_id`` (all created before any send)."""

    def __init__(self, iox2, run_id, wait, spin_time, peer_timeout, connect_timeout, stop):
        self.iox2 = iox2
        self.run_id = run_id
        self.wait = wait
        self.spin_time = spin_time
        self.peer_timeout = peer_timeout
        self.connect_timeout = connect_timeout
        self.stop = stop  # list, non-empty once a signal arrived
        self.notify_peer = True  # until the track says it busy-polls
        self.peer_id = None  # the track's iceoryx2 node id, from the welcome
        self.peer_pid = None
        try:
            self.node = (
                iox2.NodeBuilder.new()
                .name(iox2.NodeName.new(NODE_NAME))
                # iceoryx2's built-in defaults, as railvib uses: no search for a config file (a
                # file with another root path would hide the two sides from each other).
                .config(iox2.config.default())
                # This process handles SIGINT/SIGTERM itself (the `stop` flag).
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                .create(iox2.ServiceType.Ipc)
            )
            svc = {}
            for leaf, struct in rp.SERVICES.items():
                b = self.node.service_builder(rp.iox2_service_name(run_id, leaf))
                try:
                    if struct is None:
                        svc[leaf] = b.event().open_or_create()
                    else:
                        svc[leaf] = b.publish_subscribe(getattr(rp, struct)).open_or_create()
                except Exception as e:
                    hint = ""
                    if "Incompatible" in repr(e):
                        hint = (
                            f" (the peer was built against another payload layout; protocol v{rp.PROTOCOL_VERSION}"
                            " is in tools/railvib_protocol.py)"
                        )
                    raise RunError(f"cannot open service {rp.service_name(run_id, leaf)}: {e!r}{hint}") from None
            self.services = svc  # keep the port factories alive
            self.hello_pub = svc["hello"].publisher_builder().create()
            self.welcome_sub = svc["welcome"].subscriber_builder().create()
            self.ws_pub = svc[WS_LEAF].publisher_builder().create()
            self.force_sub = svc[FORCE_LEAF].subscriber_builder().create()
            self.control_pub = svc["control"].publisher_builder().create()
            self.control_sub = svc["control"].subscriber_builder().create()
            self.notifier = svc["to_track"].notifier_builder().create()
            self.listener = svc["to_vehicle"].listener_builder().create()
        except RunError:
            raise
        except Exception as e:
            raise RunError(f"iceoryx2 set-up failed: {e!r}") from None

    # ---- sending

    def send(self, pub, value, force_notify=False):
        pub.send_copy(value)
        if self.notify_peer or force_notify:
            self.notifier.notify()

    def send_control(self, kind, step, reason=""):
        c = rp.Control()
        c.sender = rp.SENDER_VEHICLE
        c.kind = kind
        c.step = step
        c.reason = rp.text_field(reason, rp.REASON_LEN)
        self.send(self.control_pub, c, force_notify=True)

    # ---- receiving

    def poll_control(self):
        """The track's Control message, if one is waiting (this side's own are skipped)."""
        while True:
            s = self.control_sub.receive()
            if s is None:
                return None
            c = rp.Control.from_buffer_copy(ctypes.string_at(s.payload_ptr, ctypes.sizeof(rp.Control)))
            s.delete()
            if c.sender != rp.SENDER_VEHICLE:
                return c

    def control_error(self, c, expected, step):
        reason = rp.field_text(c.reason)
        if c.kind == rp.CONTROL_ABORT:
            return PeerStopped(f"the track aborted the run: {reason or '(no reason given)'}")
        if c.kind == rp.CONTROL_INTERRUPTED:
            return PeerStopped(f"the track was interrupted after {c.step} steps{': ' + reason if reason else ''}")
        if c.kind == rp.CONTROL_FINISH:
            return PeerStopped(f"the track finished after {c.step} steps while this side expected {expected} at step {step}")
        return PeerStopped(f"the track sent an unknown control kind {c.kind}")

    def peer_state(self):
        """"alive", "dead" (its process died; stale resources removed) or "gone" (left) for the
        track's node, None while it is unknown or cannot be listed."""
        if self.peer_id is None:
            return None
        try:
            states = self.services[WS_LEAF].nodes
        except Exception:
            return None
        for st in states:
            try:
                view = st._0
                if view.id.value != self.peer_id:
                    continue
            except Exception:
                continue
            if isinstance(st, self.iox2.NodeState.Dead):
                try:
                    view.try_remove_stale_resources()
                except Exception:
                    pass
                return "dead"
            return "alive"
        return "gone"

    def check_peer(self, what, step):
        """Raises Interrupted on a signal and PeerStopped if the track's node died or left."""
        if self.stop:
            raise Interrupted(f"interrupted while waiting for {what} at step {step}")
        state = self.peer_state()
        if state == "dead":
            raise PeerStopped(
                f"lost the track: its process (pid {self.peer_pid}) died while this side waited for {what} at step {step}"
            )
        if state == "gone":
            raise PeerStopped(f"lost the track: it left the run without a finish or abort while this side waited for {what} at step {step}")

    def linger(self, seconds):
        """Keeps this node (and so its last, unread samples) alive until the track's node is
        gone, for at most ``seconds``: iceoryx2 drops the samples of a publisher that leaves
        before the subscriber took them, so a process that sends its abort and exits at once
        may leave the track without the reason."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and self.peer_state() == "alive":
            time.sleep(0.01)

    def wait_for(self, sub, what, step, timeout, tick=None):
        """Waits for the next sample of ``sub``: returns ("msg", sample) (the caller deletes the
        sample) or ("control", Control) when the track's control message comes first. Busy mode
        spins; event mode sleeps on the listener; hybrid spins for ``spin_time``, then sleeps.
        Every CHECK_INTERVAL of silence it checks the signal flag and the track's node and calls
        ``tick``; after ``timeout`` s it raises RunError."""
        iox2 = self.iox2
        listener = self.listener
        control_sub = self.control_sub
        mode = self.wait
        start = time.monotonic()
        next_check = start + CHECK_INTERVAL
        spins = 0
        while True:
            s = sub.receive()
            if s is not None:
                return "msg", s
            if control_sub.has_samples():
                c = self.poll_control()
                if c is not None:
                    return "control", c
            spins += 1
            if mode == "busy":
                sleep = False
                if spins & 1023:
                    continue
            elif mode == "event":
                sleep = True
            else:  # hybrid
                sleep = (spins & 15) == 0 and time.monotonic() - start >= self.spin_time
                if not sleep and spins & 1023:
                    continue
            now = time.monotonic()
            if sleep:
                ms = max(1, min(100, int((next_check - now) * 1000.0)))
                try:
                    listener.timed_wait(iox2.Duration.from_millis(ms))
                except iox2.ListenerWaitError as e:
                    # A signal ends the wait with InterruptSignal, possibly before the Python
                    # handler has set `stop`: a wake-up, the flag is checked on the next rounds.
                    if "InterruptSignal" not in repr(e):
                        raise RunError(f"event wait failed: {e!r}") from None
                now = time.monotonic()
            if self.stop or now >= next_check:
                next_check = now + CHECK_INTERVAL
                self.check_peer(what, step)
                if tick is not None:
                    tick()
                if now - start >= timeout:
                    if self.peer_id is None:
                        hint = (
                            f"; no track answered on the services {rp.service_name(self.run_id, 'hello')[:-5]}* "
                            "(is `railvib run --vehicle external --run-id` running with this run id? "
                            "--connect-timeout sets this limit)"
                        )
                    else:
                        hint = "; the track process is alive but silent (stopped or stuck?); --peer-timeout sets this limit"
                    raise RunError(f"timed out after {timeout:g} s waiting for {what} from the track at step {step}{hint}")

    def handshake(self, hello):
        """Sends the hello until the welcome arrives; returns a copy of the welcome."""
        self.send(self.hello_pub, hello, force_notify=True)
        last = [time.monotonic()]

        def resend():
            now = time.monotonic()
            if now - last[0] >= HELLO_INTERVAL:
                last[0] = now
                self.send(self.hello_pub, hello, force_notify=True)

        kind, got = self.wait_for(self.welcome_sub, "the welcome", 0, self.connect_timeout, resend)
        if kind == "control":
            raise self.control_error(got, "the welcome", 0)
        # The track's node, whose liveness check_peer() watches from now on.
        try:
            nid = got.header.node_id
            self.peer_id = nid.value
        except Exception:
            self.peer_id = None
        try:
            self.peer_pid = nid.pid(self.iox2.ServiceType.Ipc)
        except Exception:
            self.peer_pid = None
        w = rp.TrackWelcome.from_buffer_copy(ctypes.string_at(got.payload_ptr, ctypes.sizeof(rp.TrackWelcome)))
        got.delete()
        self.notify_peer = w.wait_strategy != rp.WAIT_BUSY
        return w

    def finish(self, steps):
        """Sends the finish and waits (up to the peer timeout) for the track's answer."""
        self.send_control(rp.CONTROL_FINISH, steps)
        deadline = time.monotonic() + self.peer_timeout
        while True:
            c = self.poll_control()
            if c is not None:
                if c.kind == rp.CONTROL_FINISH:
                    return
                raise self.control_error(c, "the finish answer", steps)
            if time.monotonic() >= deadline:
                raise RunError(
                    f"timed out after {self.peer_timeout:g} s waiting for the finish answer from the track after {steps} exchanges"
                )
            self.check_peer("the finish answer", steps)
            try:
                self.listener.timed_wait(self.iox2.Duration.from_millis(5))
            except self.iox2.ListenerWaitError:
                pass


# --------------------------------------------------------------------------------------------
# CSV


def fmt_e9(x: float) -> str:
    """Rust's ``format!("{:.9e}", x)``: 10 significant digits, exponent without sign padding."""
    if x != x:
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    m, _, e = f"{x:.9e}".partition("e")
    return f"{m}e{int(e)}"


# The header and number format of the vehicle.csv that railvib's own vehicle writes
# (src/output/recorder.rs VehicleRecorder::write_csv).
CSV_HEADER = "time [s],wheel_z [m],sprung_mass_z [m],primary_force [N],contact_force [N]"


# --------------------------------------------------------------------------------------------
# The run.


#: Longest time [s] the vehicle stays after its abort or interruption message, so that the
#: track can still read it (Transport.linger).
LINGER = 1.0


def tell_track(tr, kind, step, reason):
    """Sends the track an abort or interruption (best effort) and lingers until it has left."""
    try:
        tr.send_control(kind, step, reason)
        tr.linger(LINGER)
    except Exception:
        pass


def run(args, cfg, iox2, stop) -> int:
    node = VehicleNode(cfg)
    coupling = cfg["coupling"]
    wait = args.wait or coupling["wait"]
    spin_time = args.spin_time if args.spin_time is not None else coupling["spin_time"]
    peer_timeout = args.peer_timeout if args.peer_timeout is not None else coupling["peer_timeout"]
    connect_timeout = args.connect_timeout if args.connect_timeout is not None else coupling["connect_timeout"]
    say = (lambda *a: None) if args.quiet else (lambda *a: print("external_vehicle:", *a, flush=True))

    csv = None
    if args.csv:
        try:
            csv = open(args.csv, "w", encoding="ascii", buffering=1 << 20)
        except OSError as e:
            print(f"external_vehicle: error: cannot write {args.csv}: {e.strerror}", file=sys.stderr)
            return EXIT_USAGE
    try:
        tr = Transport(iox2, args.run_id, wait, spin_time, peer_timeout, connect_timeout, stop)
    except RunError as e:
        print(f"external_vehicle: error: {e}", file=sys.stderr)
        if csv is not None:
            csv.close()
        return EXIT_ERROR
    step = 0
    try:
        t_connect = time.monotonic()
        welcome = tr.handshake(node.hello(rp.WAIT_CODES[wait]))
        node.start(welcome)
        dt, n_steps, h = node.dt, node.n_steps, node.h
        m, n_sub = node.track_substeps, node.substeps
        kind = {v: k for k, v in rp.INTERFACE_KINDS.items()}[node.interface]
        plan = f"{n_steps} exchanges of {h:.6e} s ({m} track steps of {dt:.6e} s, {n_sub} vehicle steps of {node.dt_v:.6e} s)"
        if m == 1 and n_sub == 1:
            plan = f"{n_steps} steps of {dt:.6e} s"
        say(
            f"run {args.run_id}: track {rp.field_text(welcome.model_id)!r} accepted; {plan}, interface {kind} "
            f"(handshake {time.monotonic() - t_connect:.3f} s, wait {wait}, track waits "
            f"{ {v: k for k, v in rp.WAIT_CODES.items()}.get(welcome.wait_strategy, welcome.wait_strategy)})"
        )
        if csv is not None:
            rate = cfg["output"]["timeseries_rate"]
            # VehicleRecorder::new(n_exchanges, H, rate): telemetry::Schedule over exchanges,
            # the exchange nearest to each k/rate (every exchange when rate*H >= 1).
            per_step = 1.0 if args.csv_every_step else rate * h
            csv.write(CSV_HEADER + "\n")
        else:
            per_step = 0.0

        def due(n: int) -> bool:
            if per_step >= 1.0:
                return True
            if per_step <= 0.0:
                return False
            return math.floor((n + 0.5) * per_step) > math.floor((n - 0.5) * per_step)

        ws_pub, force_sub, notifier = tr.ws_pub, tr.force_sub, tr.notifier
        notify = tr.notify_peer
        memmove = ctypes.memmove
        wait_for = tr.wait_for
        isfinite = math.isfinite
        InterfaceForce = rp.InterfaceForce
        ws_size = ctypes.sizeof(rp.WheelState)
        t_start = time.perf_counter()
        if node.interface == rp.INTERFACE_CONTACT and m == 1 and n_sub == 1:
            # The per-step lockstep (communication step 0, or one at most the stable step).
            # Hot loop: locals only. The arithmetic is VehicleNode::message, then
            # CentralDifference::step over SingleWheelVehicle::internal_force_into /
            # external_forces, term by term; the internal force of the message at T_n is the one
            # of the step from T_n (the same expression of the same state).
            veh = node.vehicle
            m0g = veh.m0 * veh.g
            no_contact = 0.0 - m0g  # external_forces(0)[wheel]
            body_ext = -veh.dead_force - veh.m1 * veh.g
            k1, c1 = veh.k1, veh.c1
            dtv = node.dt_v  # == dt
            dtm0, dtm1 = dtv / veh.m0, dtv / veh.m1
            u0, u1 = node.u
            v0, v1 = node.v
            # Motion::position / velocity / acceleration with their constant sub-expressions
            # hoisted (the same operations in the same order).
            mo = node.motion
            ramp, speed, sx = mo.ramp_time, mo.speed, mo.start_x
            ramp_c = 0.5 * speed / ramp if ramp > 0.0 else 0.0
            ramp_acc = speed / ramp if ramp > 0.0 else 0.0
            cruise_x = sx + 0.5 * speed * ramp
            ws = rp.WheelState()
            ws.n_wheels = 1
            ws.applied_stiffness[0] = k1  # the diagonal of K and C at the wheel DOF
            ws.applied_damping[0] = c1
            ws_x, ws_z, ws_vz, ws_af = ws.x, ws.z, ws.vz, ws.applied_force  # views into ws
            ws_addr = ctypes.addressof(ws)
            for n in range(n_steps):
                step = n
                if stop:
                    raise Interrupted(f"interrupted at step {n}")
                t = n * h
                ws.step = n
                ws.time = t
                if t < ramp:
                    ws_x[0] = (sx + ramp_c * t * t) + 0.0
                    ws.speed = speed * t / ramp
                    ws.acceleration = ramp_acc
                else:
                    ws_x[0] = (cruise_x + speed * (t - ramp)) + 0.0
                    ws.speed = speed
                    ws.acceleration = 0.0
                s_int = k1 * (u0 - u1) + c1 * (v0 - v1)
                ws_z[0] = u0
                ws_vz[0] = v0
                ws_af[0] = no_contact - s_int
                sample = ws_pub.loan_uninit()
                memmove(sample.payload_ptr, ws_addr, ws_size)
                sample.assume_init().send()
                if notify:
                    notifier.notify()
                s = force_sub.receive()
                if s is None:
                    kind, s = wait_for(force_sub, "the interface force", n, peer_timeout)
                    if kind == "control":
                        raise tr.control_error(s, "an interface force", n)
                f = InterfaceForce.from_address(s.payload_ptr)
                f_step = f.step
                contact = f.force[0]
                s.delete()
                if f_step != n:
                    raise RunError(f"step mismatch: expected the interface force of step {n}, got step {f_step}")
                if not isfinite(contact) or not isfinite(u0):
                    raise RunError(f"the contact force diverged at step {n} (t = {t:.6e} s): force {contact!r}, wheel z {u0!r}")
                if per_step and due(n):
                    primary = -(k1 * (u1 - u0) + c1 * (v1 - v0))
                    csv.write(f"{fmt_e9(t)},{fmt_e9(u0)},{fmt_e9(u1)},{fmt_e9(primary)},{fmt_e9(contact)}\n")
                # advance(): integrate_interval(n) under the contact force
                v0 += dtm0 * ((contact - m0g) - s_int)
                u0 += dtv * v0
                v1 += dtm1 * (body_ext - -s_int)
                u1 += dtv * v1
            node.u, node.v, node.step = [u0, u1], [v0, v1], n_steps
        else:
            # Any communication step, either interface kind: VehicleNode as in vehicle_node.rs
            # (for "axle" one message ahead), the lockstep loop of lockstep.rs run_vehicle.
            outgoing = node.outgoing

            def send_due():
                for w in outgoing:
                    sample = ws_pub.loan_uninit()
                    memmove(sample.payload_ptr, ctypes.addressof(w), ws_size)
                    sample.assume_init().send()
                    if notify:
                        notifier.notify()
                outgoing.clear()

            send_due()
            for k in range(n_steps):
                step = k
                if stop:
                    raise Interrupted(f"interrupted at exchange {k}")
                s = force_sub.receive()
                if s is None:
                    kind, s = wait_for(force_sub, "the interface force", k, peer_timeout)
                    if kind == "control":
                        raise tr.control_error(s, "an interface force", k)
                f = InterfaceForce.from_address(s.payload_ptr)
                f_step, force, z_body, vz_body = f.step, f.force[0], f.z_body[0], f.vz_body[0]
                s.delete()
                if not isfinite(force) or not isfinite(node.u[0]):
                    raise RunError(
                        f"the interface force diverged at exchange {k} (t = {k * h:.6e} s): force {force!r}, wheel z {node.u[0]!r}"
                    )
                node.advance(f_step, force, z_body, vz_body)
                # The next message goes out before the bookkeeping: the track waits for it.
                send_due()
                if per_step and due(k):
                    csv.write(node.csv_row())
        step = n_steps
        wall = time.perf_counter() - t_start
        tr.finish(n_steps)
        say(
            f"finished {n_steps} exchanges in {wall:.3f} s ({wall / max(n_steps, 1) * 1e6:.2f} us per exchange, "
            f"round trip with both models); track confirmed the finish"
        )
        return EXIT_OK
    except Interrupted as e:
        print(f"external_vehicle: {e}", file=sys.stderr)
        tell_track(tr, rp.CONTROL_INTERRUPTED, step, f"the external vehicle was interrupted after {step} steps")
        return EXIT_INTERRUPTED
    except RunError as e:
        print(f"external_vehicle: error: {e}", file=sys.stderr)
        tell_track(tr, rp.CONTROL_ABORT, step, str(e))
        return EXIT_ERROR
    except PeerStopped as e:
        print(f"external_vehicle: error: {e}", file=sys.stderr)
        return EXIT_ERROR
    except Exception as e:  # an iceoryx2 call failed, or a bug: still tell the track
        print(f"external_vehicle: error: unexpected {e!r} at step {step}", file=sys.stderr)
        tell_track(tr, rp.CONTROL_ABORT, step, f"external vehicle failed: {e!r}")
        return EXIT_ERROR
    finally:
        if csv is not None:
            csv.close()


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="external_vehicle.py",
        description="External single-wheel vehicle for railvib over iceoryx2 (msgs/PROTOCOL.md).",
    )
    p.add_argument("--config", required=True, help="railvib case config (TOML); missing keys take railvib's defaults")
    p.add_argument("--run-id", required=True, help="run id R: the services are railvib/R/*")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a config field, as railvib --set")
    p.add_argument("--wait", choices=sorted(rp.WAIT_CODES), help="how to wait for the track (default coupling.wait, hybrid)")
    p.add_argument("--spin-time", type=float, metavar="S", help="hybrid spin budget before sleeping [s] (default coupling.spin_time, 2e-4)")
    p.add_argument("--connect-timeout", type=float, metavar="S", help="longest wait for the welcome [s] (default coupling.connect_timeout, 60)")
    p.add_argument("--peer-timeout", type=float, metavar="S", help="longest silence of the track while stepping [s] (default coupling.peer_timeout, 10)")
    p.add_argument("--csv", metavar="OUT.csv", help="write the vehicle's time series as railvib's vehicle.csv (decimated like railvib's CSVs)")
    p.add_argument("--csv-every-step", action="store_true", help="with --csv: one row per exchange")
    p.add_argument("--quiet", action="store_true", help="print errors only")
    a = p.parse_args(argv)
    for name in ("connect_timeout", "peer_timeout"):
        v = getattr(a, name)
        if v is not None and not (math.isfinite(v) and v > 0.0):
            p.error(f"--{name.replace('_', '-')} must be > 0")
    if a.spin_time is not None and not (math.isfinite(a.spin_time) and a.spin_time >= 0.0):
        p.error("--spin-time must be >= 0")
    if a.csv_every_step and not a.csv:
        p.error("--csv-every-step needs --csv")
    return a


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        rp.check_run_id(args.run_id)
        cfg = load_config(args.config, args.overrides)
    except (UsageError, ValueError) as e:
        print(f"external_vehicle: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    try:
        import iceoryx2 as iox2
    except ImportError as e:
        print(
            f"external_vehicle: error: the iceoryx2 binding is missing ({e}); use the interpreter that "
            "tools/python_env.sh prints",
            file=sys.stderr,
        )
        return EXIT_USAGE
    # Errors only unless IOX2_LOG_LEVEL says otherwise.
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    stop = []

    def on_signal(signum, _frame):
        stop.append(signum)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    return run(args, cfg, iox2, stop)


if __name__ == "__main__":
    sys.exit(main())
