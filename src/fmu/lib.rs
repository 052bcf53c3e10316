//! The C interface of `railvib_track.fmu`: every function of FMI 3.0 and of FMI 2.0
//! co-simulation, each a thin shim over [`railvib::fmi::slave::Slave`]. One library serves
//! both standards (their symbols do not overlap); the model description in the FMU says
//! which one a master uses.
//!
//! Model exchange, scheduled execution, FMU states, derivatives, clocks and event mode are not
//! offered: those functions log why and return an error status. No function panics on what a
//! master passes: null pointers and unknown value references are errors.

#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;

use railvib::fmi::slave::{resource_dir, Level, Logger, Slave};
use railvib::fmi::{token, FmiVersion, RESOURCE_CONFIG};

/// FMI status codes (the same numbers in FMI 2 and 3).
const OK: c_int = 0;
const WARNING: c_int = 1;
const ERROR: c_int = 3;

/// The state behind an FMI instance pointer.
struct Instance {
    slave: Slave,
    /// Strings handed out by the last get-string call (valid until the next call).
    strings: Vec<CString>,
    /// FMI 2's experiment, from setupExperiment.
    start: f64,
    stop: Option<f64>,
    /// Last successful communication point (FMI 2 GetRealStatus).
    last_time: f64,
}

/// A pointer the master owns, sent along with the logger closure.
struct Env(*mut c_void);
// SAFETY: the FMI standard makes the master responsible for the environment pointer it
// passes; the FMU only hands it back to the master's own callback.
unsafe impl Send for Env {}

fn status<T>(r: &Result<T, String>) -> c_int {
    if r.is_ok() {
        OK
    } else {
        ERROR
    }
}

unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

fn c_text(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    (p as *mut Instance).as_mut()
}

/// The FMI status and log category of a message of `level`.
fn status_and_category(level: Level) -> (c_int, &'static CStr) {
    match level {
        Level::Info => (OK, c"logAll"),
        Level::Warning => (WARNING, c"logStatusWarning"),
        Level::Error => (ERROR, c"logStatusError"),
    }
}

/// Reads `resources/config.toml` of `dir` and checks the master's token against it.
fn check_token(dir: &std::path::Path, given: Option<&str>, v: FmiVersion) -> Result<(), String> {
    let p = dir.join(RESOURCE_CONFIG);
    let text = std::fs::read_to_string(&p)
        .map_err(|e| format!("cannot read the FMU's config {}: {e}", p.display()))?;
    let want = token(&text, v);
    match given {
        Some(g) if g == want => Ok(()),
        Some(g) => Err(format!(
            "the instantiation token {g} is not this FMU's {want}: the model description and the resources come from different builds"
        )),
        None => Err("no instantiation token given".into()),
    }
}

/// A new instance on the resources at `location`, after the token check.
fn new_instance(
    name: &str,
    location: Option<&str>,
    given_token: Option<&str>,
    v: FmiVersion,
    logger: Logger,
) -> Result<*mut c_void, String> {
    let dir: PathBuf = resource_dir(location.ok_or("no resource location given")?)?;
    check_token(&dir, given_token, v)?;
    let slave = Slave::new(name, &dir, logger)?;
    Ok(Box::into_raw(Box::new(Instance {
        slave,
        strings: Vec::new(),
        start: 0.0,
        stop: None,
        last_time: 0.0,
    })) as *mut c_void)
}

// ---------------------------------------------------------------------------------------------
// FMI 3.0
// ---------------------------------------------------------------------------------------------

type Log3 = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

fn logger3(env: *mut c_void, log: Option<Log3>, logging_on: bool) -> Logger {
    let env = Env(env);
    Box::new(move |level, msg| {
        let env = &env;
        if level == Level::Info && !logging_on {
            return;
        }
        if let Some(f) = log {
            let (st, cat) = status_and_category(level);
            let m = c_text(msg);
            // SAFETY: the master's callback, with its own environment pointer.
            unsafe { f(env.0, st, cat.as_ptr(), m.as_ptr()) };
        }
    })
}

/// `fmi3GetVersion`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required_intermediate: usize,
    instance_environment: *mut c_void,
    log_message: Option<Log3>,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    let name = text(instance_name).unwrap_or("railvib_track");
    match new_instance(
        name,
        text(resource_path),
        text(instantiation_token),
        FmiVersion::V3,
        logger3(instance_environment, log_message, logging_on),
    ) {
        Ok(p) => p,
        Err(e) => {
            logger3(instance_environment, log_message, true)(
                Level::Error,
                &format!("{name}: cannot instantiate: {e}"),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateModelExchange`: not offered.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: Option<Log3>,
) -> *mut c_void {
    logger3(env, log, true)(
        Level::Error,
        "railvib_track is a co-simulation FMU only: use fmi3InstantiateCoSimulation",
    );
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: not offered.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: Option<Log3>,
) -> *mut c_void {
    logger3(env, log, true)(
        Level::Error,
        "railvib_track is a co-simulation FMU only: use fmi3InstantiateCoSimulation",
    );
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: ends the track process (killing it after 2 s) and frees everything.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(inst: *mut c_void) {
    if !inst.is_null() {
        drop(Box::from_raw(inst as *mut Instance));
    }
}

/// `fmi3SetDebugLogging`: accepted (logging goes through the callback given at
/// instantiation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    inst: *mut c_void,
    _logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    if instance(inst).is_some() {
        OK
    } else {
        ERROR
    }
}

/// `fmi3EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    inst: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> c_int {
    let Some(i) = instance(inst) else {
        return ERROR;
    };
    i.last_time = start_time;
    status(
        &i.slave
            .enter_initialization(start_time, stop_time_defined.then_some(stop_time)),
    )
}

/// `fmi3ExitInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(inst: *mut c_void) -> c_int {
    let Some(i) = instance(inst) else {
        return ERROR;
    };
    status(&i.slave.exit_initialization())
}

/// `fmi3EnterStepMode`: the FMU is in step mode after initialization already.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(inst: *mut c_void) -> c_int {
    match instance(inst) {
        Some(i) if i.slave.phase() == railvib::fmi::slave::Phase::Step => OK,
        Some(i) => {
            i.slave.log(
                Level::Error,
                "fmi3EnterStepMode outside step mode (no event mode)",
            );
            ERROR
        }
        None => ERROR,
    }
}

/// `fmi3Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(inst: *mut c_void) -> c_int {
    let Some(i) = instance(inst) else {
        return ERROR;
    };
    status(&i.slave.terminate())
}

/// `fmi3DoStep`: one communication step.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    inst: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    let Some(i) = instance(inst) else {
        return ERROR;
    };
    let r = i
        .slave
        .do_step(current_communication_point, communication_step_size);
    if r.is_ok() {
        i.last_time = current_communication_point + communication_step_size;
    }
    for p in [event_handling_needed, early_return] {
        if let Some(p) = p.as_mut() {
            *p = false;
        }
    }
    if let Some(p) = terminate_simulation.as_mut() {
        *p = r.is_err();
    }
    if let Some(p) = last_successful_time.as_mut() {
        *p = i.last_time;
    }
    status(&r)
}

/// Applies `f` to each (value reference, value) pair; the first error wins.
unsafe fn each<T>(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    n_values: usize,
    mut f: impl FnMut(&mut Instance, u32, usize) -> Result<T, String>,
) -> c_int {
    let Some(i) = instance(inst) else {
        return ERROR;
    };
    if nvr > 0 && vr.is_null() {
        i.slave.log(Level::Error, "null value-reference array");
        return ERROR;
    }
    if n_values != nvr {
        i.slave.log(
            Level::Error,
            &format!(
                "{n_values} values for {nvr} value references: this FMU has scalar variables only"
            ),
        );
        return ERROR;
    }
    let vrs = if nvr == 0 {
        &[][..]
    } else {
        std::slice::from_raw_parts(vr, nvr)
    };
    for (k, &r) in vrs.iter().enumerate() {
        if f(i, r, k).is_err() {
            return ERROR;
        }
    }
    OK
}

/// Writes `get` of each value reference into `values`.
unsafe fn get_into<T>(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    mut get: impl FnMut(&mut Instance, u32) -> Result<T, String>,
) -> c_int {
    if values.is_null() && nvr > 0 {
        return ERROR;
    }
    each(inst, vr, nvr, n_values, |i, r, k| {
        *values.add(k) = get(i, r)?;
        Ok(())
    })
}

/// Hands each value of `values` to `set` with its value reference.
unsafe fn set_from<T: Copy>(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
    mut set: impl FnMut(&mut Instance, u32, T) -> Result<(), String>,
) -> c_int {
    if values.is_null() && nvr > 0 {
        return ERROR;
    }
    each(inst, vr, nvr, n_values, |i, r, k| set(i, r, *values.add(k)))
}

/// `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    get_into(inst, vr, nvr, values, n_values, |i, r| i.slave.get_real(r))
}

/// `fmi3SetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    set_from(inst, vr, nvr, values, n_values, |i, r, x| {
        i.slave.set_real(r, x)
    })
}

/// `fmi3GetInt32`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut i32,
    n_values: usize,
) -> c_int {
    get_into(inst, vr, nvr, values, n_values, |i, r| {
        i.slave.get_integer(r)
    })
}

/// `fmi3SetInt32`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const i32,
    n_values: usize,
) -> c_int {
    set_from(inst, vr, nvr, values, n_values, |i, r, x| {
        i.slave.set_integer(r, x)
    })
}

/// `fmi3GetBoolean`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut bool,
    n_values: usize,
) -> c_int {
    get_into(inst, vr, nvr, values, n_values, |i, r| {
        i.slave.get_boolean(r)
    })
}

/// `fmi3SetBoolean`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const bool,
    n_values: usize,
) -> c_int {
    // Read as bytes: a master may pass any non-zero byte for true.
    set_from(inst, vr, nvr, values as *const u8, n_values, |i, r, b| {
        i.slave.set_boolean(r, b != 0)
    })
}

/// `fmi3GetString`: the strings stay valid until the next get-string call.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> c_int {
    if let Some(i) = instance(inst) {
        i.strings.clear();
    }
    get_into(inst, vr, nvr, values, n_values, |i, r| {
        let s = c_text(&i.slave.get_string(r)?);
        let p = s.as_ptr();
        i.strings.push(s);
        Ok(p)
    })
}

/// `fmi3SetString`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(
    inst: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const *const c_char,
    n_values: usize,
) -> c_int {
    set_from(inst, vr, nvr, values, n_values, |i, r, p| {
        let s = text(p).ok_or("a string is null or not UTF-8")?;
        i.slave.set_string(r, s)
    })
}

/// Functions of FMI 3 this FMU does not offer: each logs its name and returns an error.
macro_rules! unsupported3 {
    ($($name:ident),* $(,)?) => {$(
        #[doc = concat!("`", stringify!($name), "`: not offered by this FMU (error status).")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(inst: *mut c_void) -> c_int {
            if let Some(i) = instance(inst) {
                i.slave.log(
                    Level::Error,
                    concat!(stringify!($name), " is not supported by railvib_track (co-simulation of Float64/Int32/Boolean/String scalars, no FMU state, no event mode)"),
                );
            }
            ERROR
        }
    )*};
}

unsupported3!(
    fmi3Reset,
    fmi3EnterEventMode,
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetBinary,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);

// ---------------------------------------------------------------------------------------------
// FMI 2.0
// ---------------------------------------------------------------------------------------------

type Log2 =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks2 {
    logger: Option<Log2>,
    allocate_memory: *mut c_void,
    free_memory: *mut c_void,
    step_finished: *mut c_void,
    component_environment: *mut c_void,
}

fn logger2(env: *mut c_void, log: Option<Log2>, name: &str, logging_on: bool) -> Logger {
    let env = Env(env);
    let name = c_text(name);
    Box::new(move |level, msg| {
        let env = &env;
        if level == Level::Info && !logging_on {
            return;
        }
        if let Some(f) = log {
            let (st, cat) = status_and_category(level);
            let m = c_text(msg);
            // SAFETY: the master's callback; the message goes through "%s", never as a format.
            unsafe {
                f(
                    env.0,
                    name.as_ptr(),
                    st,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    m.as_ptr(),
                )
            };
        }
    })
}

/// `fmi2GetTypesPlatform`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate` (co-simulation only).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const Callbacks2,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let name = text(instance_name).unwrap_or("railvib_track");
    let (log, env) = match functions.as_ref() {
        Some(f) => (f.logger, f.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    if fmu_type != 1 {
        logger2(env, log, name, true)(
            Level::Error,
            "railvib_track is a co-simulation FMU only (fmuType must be fmi2CoSimulation)",
        );
        return std::ptr::null_mut();
    }
    match new_instance(
        name,
        text(fmu_resource_location),
        text(fmu_guid),
        FmiVersion::V2,
        logger2(env, log, name, logging_on != 0),
    ) {
        Ok(p) => p,
        Err(e) => {
            logger2(env, log, name, true)(
                Level::Error,
                &format!("{name}: cannot instantiate: {e}"),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    fmi3FreeInstance(c)
}

/// `fmi2SetDebugLogging`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    _logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    if instance(c).is_some() {
        OK
    } else {
        ERROR
    }
}

/// `fmi2SetupExperiment`: the start time, and the stop time that becomes the run's end.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> c_int {
    let Some(i) = instance(c) else {
        return ERROR;
    };
    i.start = start_time;
    i.last_time = start_time;
    i.stop = (stop_time_defined != 0).then_some(stop_time);
    OK
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    let Some(i) = instance(c) else {
        return ERROR;
    };
    status(&i.slave.enter_initialization(i.start, i.stop))
}

/// `fmi2ExitInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    fmi3ExitInitializationMode(c)
}

/// `fmi2Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    fmi3Terminate(c)
}

/// `fmi2DoStep`.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: c_int,
) -> c_int {
    let Some(i) = instance(c) else {
        return ERROR;
    };
    let r = i
        .slave
        .do_step(current_communication_point, communication_step_size);
    if r.is_ok() {
        i.last_time = current_communication_point + communication_step_size;
    }
    status(&r)
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
) -> c_int {
    fmi3GetFloat64(c, vr, nvr, values, nvr)
}

/// `fmi2SetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
) -> c_int {
    fmi3SetFloat64(c, vr, nvr, values, nvr)
}

/// `fmi2GetInteger`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut c_int,
) -> c_int {
    fmi3GetInt32(c, vr, nvr, values, nvr)
}

/// `fmi2SetInteger`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const c_int,
) -> c_int {
    fmi3SetInt32(c, vr, nvr, values, nvr)
}

/// `fmi2GetBoolean` (fmi2Boolean is an int).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut c_int,
) -> c_int {
    get_into(c, vr, nvr, values, nvr, |i, r| {
        i.slave.get_boolean(r).map(c_int::from)
    })
}

/// `fmi2SetBoolean`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const c_int,
) -> c_int {
    set_from(c, vr, nvr, values, nvr, |i, r, b| {
        i.slave.set_boolean(r, b != 0)
    })
}

/// `fmi2GetString`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
) -> c_int {
    fmi3GetString(c, vr, nvr, values, nvr)
}

/// `fmi2SetString`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const *const c_char,
) -> c_int {
    fmi3SetString(c, vr, nvr, values, nvr)
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` (kind 2) only.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    let Some(i) = instance(c) else {
        return ERROR;
    };
    match (kind, value.as_mut()) {
        (2, Some(v)) => {
            *v = i.last_time;
            OK
        }
        _ => {
            i.slave.log(
                Level::Error,
                "fmi2GetRealStatus answers fmi2LastSuccessfulTime only",
            );
            ERROR
        }
    }
}

/// Functions of FMI 2 this FMU does not offer: each logs its name and returns an error.
macro_rules! unsupported2 {
    ($($name:ident),* $(,)?) => {$(
        #[doc = concat!("`", stringify!($name), "`: not offered by this FMU (error status).")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void) -> c_int {
            if let Some(i) = instance(c) {
                i.slave.log(
                    Level::Error,
                    concat!(stringify!($name), " is not supported by railvib_track (no FMU state, no derivatives, synchronous steps)"),
                );
            }
            ERROR
        }
    )*};
}

unsupported2!(
    fmi2Reset,
    fmi2GetFMUstate,
    fmi2SetFMUstate,
    fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate,
    fmi2GetDirectionalDerivative,
    fmi2SetRealInputDerivatives,
    fmi2GetRealOutputDerivatives,
    fmi2CancelStep,
    fmi2GetStatus,
    fmi2GetIntegerStatus,
    fmi2GetBooleanStatus,
    fmi2GetStringStatus,
);
