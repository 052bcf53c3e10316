/*
 * railvib step protocol, version 3: the five iceoryx2 payloads as C11 structs.
 *
 * The source of truth is src/coupling/messages.rs; msgs/PROTOCOL.md documents every field (unit,
 * meaning, sequence) and tools/railvib_protocol.py is the Python mirror.
 * tests/test_protocol_layout.rs compiles this header and checks every size, offset, constant and
 * type name against the Rust definitions.
 *
 * All payloads are fixed size, little-endian, naturally aligned (8 bytes) and without padding or
 * pointers. Arrays hold RAILVIB_MAX_WHEELS entries of which `n_wheels` are used. Units are SI,
 * z is up. Text fields are NUL-padded UTF-8 (at least one NUL).
 *
 * With the iceoryx2 C binding, a service must announce the payload type name of the
 * RAILVIB_*_TYPE_NAME macros (the Rust #[type_name]), sizeof and alignof of the struct, e.g.
 *   iox2_service_builder_pub_sub_set_payload_type_details(
 *       &builder, iox2_type_variant_e_FIXED_SIZE,
 *       RAILVIB_WHEEL_STATE_TYPE_NAME, strlen(RAILVIB_WHEEL_STATE_TYPE_NAME),
 *       sizeof(railvib_wheel_state), RAILVIB_ALIGNOF(railvib_wheel_state));
 * otherwise opening the service fails with an incompatible-types error.
 *
 * Version 3 exchanges once per communication step H = m * dt (m track solver steps per exchange,
 * TrackWelcome.substeps; m = 1 is one exchange per solver step, bit-identical to version 2).
 * The handshake payloads (hello, welcome, control) keep their version-2 size and offsets on
 * their version-2 service names, so a peer of another version can still open them and be refused
 * by protocol_version; the per-exchange payloads changed and travel on services whose names
 * carry the version (RAILVIB_SERVICE_WHEEL_STATE, RAILVIB_SERVICE_INTERFACE_FORCE: ".v3").
 */
#ifndef RAILVIB_PROTOCOL_H
#define RAILVIB_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>
#if defined(__cplusplus)
#define RAILVIB_ALIGNOF(t) alignof(t)
#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
#include <assert.h> /* static_assert */
#define RAILVIB_ALIGNOF(t) _Alignof(t)
#else
#error "railvib_protocol.h needs C11 or C++11 (static_assert, alignof)"
#endif

#define RAILVIB_PROTOCOL_VERSION 3u
#define RAILVIB_MAX_WHEELS 8
/* Length of the model-identity text fields [bytes]. */
#define RAILVIB_TEXT_LEN 64
/* Length of the reason text fields (refusal, abort) [bytes]. */
#define RAILVIB_REASON_LEN 128

/* iceoryx2 payload type names (must match exactly). */
#define RAILVIB_VEHICLE_HELLO_TYPE_NAME "railvib::VehicleHello"
#define RAILVIB_TRACK_WELCOME_TYPE_NAME "railvib::TrackWelcome"
#define RAILVIB_WHEEL_STATE_TYPE_NAME "railvib::WheelState"
#define RAILVIB_INTERFACE_FORCE_TYPE_NAME "railvib::InterfaceForce"
#define RAILVIB_CONTROL_TYPE_NAME "railvib::Control"

/* Service names of run R: "railvib/" R "/" leaf. The per-exchange leaves end in the version
 * suffix (a peer of another version never opens them with its own layout); the handshake leaves
 * do not (their layouts are frozen, so every version can read the refusal). */
#define RAILVIB_SERVICE_PREFIX "railvib/"
#define RAILVIB_STEP_SERVICE_SUFFIX ".v3"
#define RAILVIB_SERVICE_HELLO "hello"                          /* pub-sub, vehicle -> track */
#define RAILVIB_SERVICE_WELCOME "welcome"                      /* pub-sub, track -> vehicle */
#define RAILVIB_SERVICE_WHEEL_STATE "wheel_state.v3"           /* pub-sub, vehicle -> track */
#define RAILVIB_SERVICE_INTERFACE_FORCE "interface_force.v3"   /* pub-sub, track -> vehicle */
#define RAILVIB_SERVICE_CONTROL "control"                      /* pub-sub, both directions */
#define RAILVIB_SERVICE_TO_TRACK "to_track"                    /* event, vehicle wakes track */
#define RAILVIB_SERVICE_TO_VEHICLE "to_vehicle"                /* event, track wakes vehicle */

/* VehicleHello.interface_kind (coupling.interface): which side owns each wheel's interface
 * body (the rigid wheel on the beam track, the axle body on the plane track). */
enum railvib_interface_kind {
    /* "contact": the vehicle owns the body and sends its state; the track returns the
     * impulse-averaged interface force over the exchange. */
    RAILVIB_INTERFACE_CONTACT = 1,
    /* "axle": the body lives in the track; the vehicle sends the other forces on the body and
     * gets the body's state back. */
    RAILVIB_INTERFACE_AXLE = 2
};

/* VehicleHello.wait_strategy, TrackWelcome.wait_strategy */
enum railvib_wait_code {
    RAILVIB_WAIT_BUSY = 0,  /* spins on the subscriber: the peer may skip its notify */
    RAILVIB_WAIT_EVENT = 1, /* sleeps on the event listener until notified */
    RAILVIB_WAIT_HYBRID = 2 /* spins for a bounded time, then sleeps on the listener */
};

/* Control.sender */
enum railvib_sender {
    RAILVIB_SENDER_TRACK = 1,
    RAILVIB_SENDER_VEHICLE = 2
};

/* Control.kind */
enum railvib_control_kind {
    RAILVIB_CONTROL_FINISH = 1,     /* all exchanges taken; the track answers the vehicle's finish */
    RAILVIB_CONTROL_ABORT = 2,      /* stops because of an error described in `reason` */
    RAILVIB_CONTROL_INTERRUPTED = 3 /* stops because it was asked to (SIGINT/SIGTERM) */
};

/* Vehicle -> track, once before stepping (resent every 100 ms until the welcome). Layout frozen
 * since version 2. */
typedef struct railvib_vehicle_hello {
    uint32_t protocol_version;                 /* RAILVIB_PROTOCOL_VERSION of the sender */
    uint32_t interface_kind;                   /* enum railvib_interface_kind */
    uint32_t n_wheels;                         /* 1 ..= RAILVIB_MAX_WHEELS */
    uint32_t wait_strategy;                    /* enum railvib_wait_code of the vehicle */
    uint32_t wheel_state_size;                 /* sizeof(railvib_wheel_state) [bytes] */
    uint32_t interface_force_size;             /* sizeof(railvib_interface_force) [bytes] */
    uint32_t control_size;                     /* sizeof(railvib_control) [bytes] */
    uint32_t communication_step_ns;            /* coupling.communication_step [ns]; 0 = solver step */
    double dt_limit;                           /* stable step of the vehicle alone [s], inf if none */
    double interface_mass[RAILVIB_MAX_WHEELS]; /* mass carrying each interface point [kg] */
    double static_load[RAILVIB_MAX_WHEELS];    /* static vertical wheel load [N], compressive */
    double start_x[RAILVIB_MAX_WHEELS];        /* wheel position at t = 0 [m] */
    uint8_t model_id[RAILVIB_TEXT_LEN];        /* vehicle model identity, NUL-padded UTF-8 */
} railvib_vehicle_hello;

/* Track -> vehicle, answer to the hello. Layout frozen since version 2. */
typedef struct railvib_track_welcome {
    uint32_t protocol_version;           /* RAILVIB_PROTOCOL_VERSION of the sender */
    uint32_t accepted;                   /* 1 accepted, 0 refused (see reason) */
    uint32_t n_wheels;                   /* wheels in use */
    uint32_t wait_strategy;              /* enum railvib_wait_code of the track */
    uint32_t interface_force_size;       /* sizeof(railvib_interface_force) [bytes] */
    uint32_t substeps;                   /* track solver steps per exchange m >= 1; H = m * dt */
    double dt;                           /* the track's solver step [s], <= the vehicle's dt_limit */
    uint64_t n_steps;                    /* exchanges to run (m = 1: the steps) */
    double static_z[RAILVIB_MAX_WHEELS]; /* static interface displacement [m], z up */
    uint8_t model_id[RAILVIB_TEXT_LEN];  /* track model identity, NUL-padded UTF-8 */
    uint8_t reason[RAILVIB_REASON_LEN];  /* why refused, NUL-padded UTF-8 (empty if accepted) */
} railvib_track_welcome;

/* Vehicle -> track, at every exchange k: the interface at T_k = k * H. */
typedef struct railvib_wheel_state {
    uint64_t step;                            /* exchange index k */
    double time;                              /* T_k = k * H [s] */
    uint32_t n_wheels;                        /* wheels in use */
    uint32_t reserved;                        /* 0 */
    double x[RAILVIB_MAX_WHEELS];             /* wheel position along the track at T_k [m] */
    double z[RAILVIB_MAX_WHEELS];             /* interface body displacement at T_k [m], z up
                                                 (axle: the vehicle's prediction; enters only
                                                 F_s below) */
    double vz[RAILVIB_MAX_WHEELS];            /* interface body velocity at T_k - dt/2 [m/s]
                                                 (axle: as z) */
    double applied_force[RAILVIB_MAX_WHEELS]; /* every force on the body but the interface force
                                                 at T_k [N], z up: suspension (velocities at
                                                 T_k - dt/2), weight, dead loads */
    double applied_stiffness[RAILVIB_MAX_WHEELS]; /* k_b = -dF/dz_b >= 0 of applied_force in
                                                 its own body's displacement [N/m] (the
                                                 primary suspension's diagonal) */
    double applied_damping[RAILVIB_MAX_WHEELS]; /* c_b = -dF/dvz_b >= 0 of applied_force in its
                                                 own body's velocity [N*s/m]. The track
                                                 predicts only the vehicle's share
                                                 F_s = applied_force + k_b*z + c_b*vz and
                                                 applies F_s(tau) - k_b*z_b - c_b*vz_b */
    double speed;                             /* travel speed at T_k [m/s] */
    double acceleration;                      /* travel acceleration at T_k [m/s^2]; positions in
                                                 the interval: x + speed*tau + acceleration*tau^2/2 */
} railvib_wheel_state;

/* Track -> vehicle, answer to the wheel state of exchange k, after the m track sub-steps
 * t_j = T_k + j * dt, j = 0 .. m-1. */
typedef struct railvib_interface_force {
    uint64_t step;                           /* k (echo of the wheel state) */
    double time;                             /* T_k [s] */
    uint32_t n_wheels;                       /* wheels in use */
    uint32_t reserved;                       /* 0 */
    double force[RAILVIB_MAX_WHEELS];        /* interface force, impulse average (1/m) sum_j F(t_j)
                                                [N], >= 0, pushes the body up (m = 1: F(T_k)) */
    double z_rail[RAILVIB_MAX_WHEELS];       /* rail displacement under the wheel at T_k [m] */
    double vz_rail[RAILVIB_MAX_WHEELS];      /* rail velocity under the wheel at T_k - dt/2 [m/s] */
    uint32_t in_contact[RAILVIB_MAX_WHEELS]; /* 1 in contact at T_k, 0 contact lost */
    double force_end[RAILVIB_MAX_WHEELS];    /* interface force of the last sub-step, at
                                                T_k + H - dt [N] */
    double z_body[RAILVIB_MAX_WHEELS];       /* the track's interface body at T_k + H [m] (axle:
                                                the body; contact: end of the prediction) */
    double vz_body[RAILVIB_MAX_WHEELS];      /* its velocity at T_k + H - dt/2 [m/s] */
} railvib_interface_force;

/* Either direction, at the end of a run: finish, abort or interruption. */
typedef struct railvib_control {
    uint32_t sender;                    /* enum railvib_sender */
    uint32_t kind;                      /* enum railvib_control_kind */
    uint64_t step;                      /* exchanges the sender has completed */
    uint8_t reason[RAILVIB_REASON_LEN]; /* NUL-padded UTF-8; empty for finish */
} railvib_control;

static_assert(sizeof(double) == 8, "railvib protocol: double must be IEEE-754 binary64");
static_assert(sizeof(railvib_vehicle_hello) == 296, "railvib_vehicle_hello size");
static_assert(sizeof(railvib_track_welcome) == 296, "railvib_track_welcome size");
static_assert(sizeof(railvib_wheel_state) == 424, "railvib_wheel_state size");
static_assert(sizeof(railvib_interface_force) == 440, "railvib_interface_force size");
static_assert(sizeof(railvib_control) == 144, "railvib_control size");
static_assert(RAILVIB_ALIGNOF(railvib_vehicle_hello) == 8, "railvib_vehicle_hello alignment");
static_assert(RAILVIB_ALIGNOF(railvib_track_welcome) == 8, "railvib_track_welcome alignment");
static_assert(RAILVIB_ALIGNOF(railvib_wheel_state) == 8, "railvib_wheel_state alignment");
static_assert(RAILVIB_ALIGNOF(railvib_interface_force) == 8, "railvib_interface_force alignment");
static_assert(RAILVIB_ALIGNOF(railvib_control) == 8, "railvib_control alignment");

static_assert(offsetof(railvib_vehicle_hello, communication_step_ns) == 28, "VehicleHello.communication_step_ns");
static_assert(offsetof(railvib_vehicle_hello, dt_limit) == 32, "VehicleHello.dt_limit");
static_assert(offsetof(railvib_vehicle_hello, interface_mass) == 40, "VehicleHello.interface_mass");
static_assert(offsetof(railvib_vehicle_hello, static_load) == 104, "VehicleHello.static_load");
static_assert(offsetof(railvib_vehicle_hello, start_x) == 168, "VehicleHello.start_x");
static_assert(offsetof(railvib_vehicle_hello, model_id) == 232, "VehicleHello.model_id");
static_assert(offsetof(railvib_track_welcome, substeps) == 20, "TrackWelcome.substeps");
static_assert(offsetof(railvib_track_welcome, dt) == 24, "TrackWelcome.dt");
static_assert(offsetof(railvib_track_welcome, n_steps) == 32, "TrackWelcome.n_steps");
static_assert(offsetof(railvib_track_welcome, static_z) == 40, "TrackWelcome.static_z");
static_assert(offsetof(railvib_track_welcome, model_id) == 104, "TrackWelcome.model_id");
static_assert(offsetof(railvib_track_welcome, reason) == 168, "TrackWelcome.reason");
static_assert(offsetof(railvib_wheel_state, x) == 24, "WheelState.x");
static_assert(offsetof(railvib_wheel_state, z) == 88, "WheelState.z");
static_assert(offsetof(railvib_wheel_state, vz) == 152, "WheelState.vz");
static_assert(offsetof(railvib_wheel_state, applied_force) == 216, "WheelState.applied_force");
static_assert(offsetof(railvib_wheel_state, applied_stiffness) == 280, "WheelState.applied_stiffness");
static_assert(offsetof(railvib_wheel_state, applied_damping) == 344, "WheelState.applied_damping");
static_assert(offsetof(railvib_wheel_state, speed) == 408, "WheelState.speed");
static_assert(offsetof(railvib_wheel_state, acceleration) == 416, "WheelState.acceleration");
static_assert(offsetof(railvib_interface_force, force) == 24, "InterfaceForce.force");
static_assert(offsetof(railvib_interface_force, z_rail) == 88, "InterfaceForce.z_rail");
static_assert(offsetof(railvib_interface_force, vz_rail) == 152, "InterfaceForce.vz_rail");
static_assert(offsetof(railvib_interface_force, in_contact) == 216, "InterfaceForce.in_contact");
static_assert(offsetof(railvib_interface_force, force_end) == 248, "InterfaceForce.force_end");
static_assert(offsetof(railvib_interface_force, z_body) == 312, "InterfaceForce.z_body");
static_assert(offsetof(railvib_interface_force, vz_body) == 376, "InterfaceForce.vz_body");
static_assert(offsetof(railvib_control, step) == 8, "Control.step");
static_assert(offsetof(railvib_control, reason) == 16, "Control.reason");

#endif /* RAILVIB_PROTOCOL_H */
