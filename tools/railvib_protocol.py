#!/usr/bin/env python3
"""ctypes mirror of the railvib step protocol (version 3).

The source of truth is ``src/coupling/messages.rs``; ``msgs/PROTOCOL.md`` documents every field
and ``msgs/railvib_protocol.h`` is the C mirror. ``tests/test_protocol_layout.rs`` checks this
module's sizes, offsets, constants and type names against the Rust definitions by running::

    python tools/railvib_protocol.py --layout      # {struct: {"size", "align", "type_name", "fields", "field_sizes"}}
    python tools/railvib_protocol.py --constants   # {name: value}

This module needs only the standard library; :func:`service_name` returns plain strings, and the
iceoryx2 binding (``pip install iceoryx2==0.10.0``) is imported only by :func:`iox2_service_name`.
Each struct has a ``type_name()`` staticmethod: the iceoryx2 binding uses it as the payload type
name, which must equal the Rust ``#[type_name(..)]`` for the services to open.

Version 3 exchanges once per communication step H = m·dt (``TrackWelcome.substeps`` = m track
solver steps per exchange; m = 1 is the version-2 arithmetic bit for bit). The handshake payloads
(``VehicleHello``, ``TrackWelcome``, ``Control``) keep their version-2 size and offsets on their
version-2 service names, so a peer of another version can open them and be refused by
``protocol_version``; the per-exchange payloads travel on services whose names carry the version
(``wheel_state.v3``, ``interface_force.v3``, see :data:`STEP_SERVICE_SUFFIX`).
"""

import ctypes
import json
import sys

if sys.byteorder != "little":  # pragma: no cover - the protocol is little-endian
    raise ImportError("the railvib protocol is little-endian; this host is big-endian")

#: Protocol version; a peer with another version is refused at the handshake.
PROTOCOL_VERSION = 3
#: Suffix of the per-exchange service names: a peer of another version never opens them.
STEP_SERVICE_SUFFIX = ".v3"
#: Largest number of wheels a message carries.
MAX_WHEELS = 8
#: Length of the model-identity text fields [bytes], NUL-padded UTF-8.
TEXT_LEN = 64
#: Length of the reason text fields (refusal, abort) [bytes], NUL-padded UTF-8.
REASON_LEN = 128

# InterfaceKind (coupling.interface): which side owns each wheel's interface body.
INTERFACE_CONTACT = 1  #: "contact": the vehicle owns the body, sends its state, gets the impulse-averaged force
INTERFACE_AXLE = 2  #: "axle": the body lives in the track; the vehicle sends the other forces, gets the body state
INTERFACE_KINDS = {"contact": INTERFACE_CONTACT, "axle": INTERFACE_AXLE}

# WaitCode
WAIT_BUSY = 0  #: spins on the subscriber; the peer need not notify
WAIT_EVENT = 1  #: sleeps on the event listener until notified
WAIT_HYBRID = 2  #: spins for a bounded time, then sleeps on the event listener
WAIT_CODES = {"busy": WAIT_BUSY, "event": WAIT_EVENT, "hybrid": WAIT_HYBRID}

# Control.sender
SENDER_TRACK = 1
SENDER_VEHICLE = 2

# Control.kind
CONTROL_FINISH = 1  #: all exchanges taken (the track answers the vehicle's finish with its own)
CONTROL_ABORT = 2  #: stops because of an error described in `reason`
CONTROL_INTERRUPTED = 3  #: stops because it was asked to (SIGINT/SIGTERM)
CONTROL_KINDS = {CONTROL_FINISH: "finish", CONTROL_ABORT: "abort", CONTROL_INTERRUPTED: "interrupted"}

#: Service leaves under ``railvib/<run id>/``: (leaf, payload struct name or None for events).
#: The per-exchange leaves carry :data:`STEP_SERVICE_SUFFIX`; the handshake leaves do not.
SERVICES = {
    "hello": "VehicleHello",  # pub-sub, vehicle -> track
    "welcome": "TrackWelcome",  # pub-sub, track -> vehicle
    "wheel_state" + STEP_SERVICE_SUFFIX: "WheelState",  # pub-sub, vehicle -> track, every exchange
    "interface_force" + STEP_SERVICE_SUFFIX: "InterfaceForce",  # pub-sub, track -> vehicle, every exchange
    "control": "Control",  # pub-sub, both directions
    "to_track": None,  # event, the vehicle wakes the track
    "to_vehicle": None,  # event, the track wakes the vehicle
}

_u32 = ctypes.c_uint32
_u64 = ctypes.c_uint64
_f64 = ctypes.c_double
_wheels_f64 = _f64 * MAX_WHEELS
_wheels_u32 = _u32 * MAX_WHEELS
_text = ctypes.c_uint8 * TEXT_LEN
_reason = ctypes.c_uint8 * REASON_LEN


class VehicleHello(ctypes.Structure):
    """Vehicle -> track, once before stepping (resent every 100 ms until the welcome); layout
    frozen since version 2."""

    _fields_ = [
        ("protocol_version", _u32),  # PROTOCOL_VERSION of the sender
        ("interface_kind", _u32),  # INTERFACE_*
        ("n_wheels", _u32),  # 1 ..= MAX_WHEELS
        ("wait_strategy", _u32),  # WAIT_* of the vehicle
        ("wheel_state_size", _u32),  # sizeof(WheelState) on the sender [bytes]
        ("interface_force_size", _u32),  # sizeof(InterfaceForce) on the sender [bytes]
        ("control_size", _u32),  # sizeof(Control) on the sender [bytes]
        ("communication_step_ns", _u32),  # coupling.communication_step [ns]; 0 = the solver step
        ("dt_limit", _f64),  # stable step of the vehicle alone [s] (inf if none)
        ("interface_mass", _wheels_f64),  # mass carrying each interface point [kg]
        ("static_load", _wheels_f64),  # static vertical wheel load [N], compressive
        ("start_x", _wheels_f64),  # wheel position at t = 0 [m]
        ("model_id", _text),  # NUL-padded UTF-8
    ]

    @staticmethod
    def type_name() -> str:
        return "railvib::VehicleHello"


class TrackWelcome(ctypes.Structure):
    """Track -> vehicle, answer to the hello; layout frozen since version 2."""

    _fields_ = [
        ("protocol_version", _u32),
        ("accepted", _u32),  # 1 accepted, 0 refused (see reason)
        ("n_wheels", _u32),
        ("wait_strategy", _u32),  # WAIT_* of the track
        ("interface_force_size", _u32),  # sizeof(InterfaceForce) on the sender [bytes]
        ("substeps", _u32),  # track solver steps per exchange m >= 1; H = m*dt
        ("dt", _f64),  # the track's solver step [s], <= the vehicle's dt_limit
        ("n_steps", _u64),  # exchanges to run (m = 1: the steps)
        ("static_z", _wheels_f64),  # static interface displacement [m], z up
        ("model_id", _text),
        ("reason", _reason),  # why refused (empty when accepted)
    ]

    @staticmethod
    def type_name() -> str:
        return "railvib::TrackWelcome"


class WheelState(ctypes.Structure):
    """Vehicle -> track, at every exchange k: the interface at T_k = k*H.

    The track predicts only the vehicle's share of the force on each body,
    F_s = applied_force + applied_stiffness*z + applied_damping*vz (linearly extrapolated from the
    previous exchange's F_s within the interval), and takes the body's own share at the body's
    actual place: F = F_s(tau) - k_b*z_b - c_b*vz_b (msgs/PROTOCOL.md)."""

    _fields_ = [
        ("step", _u64),  # exchange index k
        ("time", _f64),  # T_k = k*H [s]
        ("n_wheels", _u32),
        ("reserved", _u32),  # 0
        ("x", _wheels_f64),  # wheel position along the track at T_k [m]
        ("z", _wheels_f64),  # interface body displacement at T_k [m], z up (axle: the vehicle's prediction; enters only F_s)
        ("vz", _wheels_f64),  # interface body velocity at T_k - dt/2 [m/s] (axle: as z)
        ("applied_force", _wheels_f64),  # every force on the body but the interface force, at T_k [N], z up
        ("applied_stiffness", _wheels_f64),  # k_b = -dF/dz_b >= 0 of applied_force in its own body's displacement [N/m]
        ("applied_damping", _wheels_f64),  # c_b = -dF/dvz_b >= 0 of applied_force in its own body's velocity [N*s/m]
        ("speed", _f64),  # travel speed at T_k [m/s]
        ("acceleration", _f64),  # travel acceleration at T_k [m/s^2]; x(tau) = x + speed*tau + acceleration*tau^2/2
    ]

    @staticmethod
    def type_name() -> str:
        return "railvib::WheelState"


class InterfaceForce(ctypes.Structure):
    """Track -> vehicle, answer to the WheelState of exchange k, after the m track sub-steps
    t_j = T_k + j*dt, j = 0 .. m-1."""

    _fields_ = [
        ("step", _u64),  # k (echo of the WheelState)
        ("time", _f64),  # T_k [s]
        ("n_wheels", _u32),
        ("reserved", _u32),  # 0
        ("force", _wheels_f64),  # impulse-averaged interface force (1/m) sum_j F(t_j) [N], >= 0, pushes the body up
        ("z_rail", _wheels_f64),  # rail displacement under the wheel at T_k [m]
        ("vz_rail", _wheels_f64),  # rail velocity under the wheel at T_k - dt/2 [m/s]
        ("in_contact", _wheels_u32),  # 1 in contact at T_k, 0 contact lost
        ("force_end", _wheels_f64),  # interface force of the last sub-step, at T_k + H - dt [N]
        ("z_body", _wheels_f64),  # the track's interface body at T_k + H [m] (axle: the body; contact: prediction)
        ("vz_body", _wheels_f64),  # its velocity at T_k + H - dt/2 [m/s]
    ]

    @staticmethod
    def type_name() -> str:
        return "railvib::InterfaceForce"


class Control(ctypes.Structure):
    """Either direction, at the end of a run: finish, abort or interruption."""

    _fields_ = [
        ("sender", _u32),  # SENDER_*
        ("kind", _u32),  # CONTROL_*
        ("step", _u64),  # exchanges the sender has completed
        ("reason", _reason),  # NUL-padded UTF-8; empty for finish
    ]

    @staticmethod
    def type_name() -> str:
        return "railvib::Control"


#: The five payloads in protocol order.
STRUCTS = (VehicleHello, TrackWelcome, WheelState, InterfaceForce, Control)

#: Sizes [bytes] fixed by the protocol (checked at import).
SIZES = {"VehicleHello": 296, "TrackWelcome": 296, "WheelState": 424, "InterfaceForce": 440, "Control": 144}

for _s in STRUCTS:
    if ctypes.sizeof(_s) != SIZES[_s.__name__] or ctypes.alignment(_s) != 8:
        raise ImportError(f"{_s.__name__}: ctypes layout {ctypes.sizeof(_s)} bytes, protocol {SIZES[_s.__name__]}")


def text_field(s: str, n: int):
    """``s`` as a NUL-padded ``c_uint8 * n`` field: UTF-8, truncated at a character boundary,
    at least one NUL kept (as ``text_field`` in messages.rs)."""
    b = s.encode("utf-8")
    end = min(len(b), max(n - 1, 0))
    while end < len(b) and (b[end] & 0xC0) == 0x80:
        end -= 1
    out = (ctypes.c_uint8 * n)()
    ctypes.memmove(out, b, end)
    return out


def field_text(f) -> str:
    """The text of a NUL-padded field (invalid UTF-8 replaced, as ``field_text`` in Rust)."""
    b = bytes(f)
    end = b.find(b"\0")
    return (b if end < 0 else b[:end]).decode("utf-8", errors="replace")


def service_name(run_id: str, leaf: str) -> str:
    """Full iceoryx2 service name of ``leaf`` (a key of :data:`SERVICES`) in run ``run_id``."""
    if leaf in ("wheel_state", "interface_force"):
        raise ValueError(f"the per-exchange service is {leaf + STEP_SERVICE_SUFFIX!r} in protocol {PROTOCOL_VERSION}; use step_service()")
    if leaf not in SERVICES:
        raise ValueError(f"unknown service {leaf!r}; one of {', '.join(SERVICES)}")
    return f"railvib/{run_id}/{leaf}"


def step_service(run_id: str, leaf: str) -> str:
    """Full name of a per-exchange service (``"wheel_state"`` or ``"interface_force"``) in run
    ``run_id``: the leaf with :data:`STEP_SERVICE_SUFFIX` (``step_service`` in ipc.rs)."""
    return service_name(run_id, leaf + STEP_SERVICE_SUFFIX)


def check_run_id(run_id: str) -> None:
    """Raises ValueError unless ``run_id`` is 1 ..= 64 characters of letters, digits, ``_-.``
    (the rule of the railvib command line)."""
    ok = 0 < len(run_id) <= 64 and all(c.isascii() and (c.isalnum() or c in "_-.") for c in run_id)
    if not ok:
        raise ValueError(f"run id {run_id!r} must be 1 ..= 64 characters of letters, digits, '_', '-', '.'")


def iox2_service_name(run_id: str, leaf: str):
    """:func:`service_name` as an ``iceoryx2.ServiceName`` (imports the binding)."""
    import iceoryx2 as iox2

    return iox2.ServiceName.new(service_name(run_id, leaf))


def layout() -> dict:
    """{struct: {"size", "align", "type_name", "fields": {name: offset}, "field_sizes": {name: size}}}."""
    out = {}
    for s in STRUCTS:
        fields = {name: getattr(s, name).offset for name, _ in s._fields_}
        sizes = {name: getattr(s, name).size for name, _ in s._fields_}
        out[s.__name__] = {
            "size": ctypes.sizeof(s),
            "align": ctypes.alignment(s),
            "type_name": s.type_name(),
            "fields": fields,
            "field_sizes": sizes,
        }
    return out


def constants() -> dict:
    """Protocol constants and enum values by the names of msgs/railvib_protocol.h (without the
    ``RAILVIB_`` prefix)."""
    return {
        "PROTOCOL_VERSION": PROTOCOL_VERSION,
        "MAX_WHEELS": MAX_WHEELS,
        "TEXT_LEN": TEXT_LEN,
        "REASON_LEN": REASON_LEN,
        "INTERFACE_CONTACT": INTERFACE_CONTACT,
        "INTERFACE_AXLE": INTERFACE_AXLE,
        "WAIT_BUSY": WAIT_BUSY,
        "WAIT_EVENT": WAIT_EVENT,
        "WAIT_HYBRID": WAIT_HYBRID,
        "SENDER_TRACK": SENDER_TRACK,
        "SENDER_VEHICLE": SENDER_VEHICLE,
        "CONTROL_FINISH": CONTROL_FINISH,
        "CONTROL_ABORT": CONTROL_ABORT,
        "CONTROL_INTERRUPTED": CONTROL_INTERRUPTED,
    }


def _main(argv) -> int:
    import argparse

    p = argparse.ArgumentParser(description="Print the railvib protocol layout or constants as JSON.")
    p.add_argument("--layout", action="store_true", help="struct sizes, field offsets and type names")
    p.add_argument("--constants", action="store_true", help="protocol constants and enum values")
    a = p.parse_args(argv)
    if a.layout == a.constants:
        p.error("give exactly one of --layout, --constants")
    print(json.dumps(layout() if a.layout else constants(), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
