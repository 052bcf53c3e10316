//! One FMU instance: the master's side of a `railvib track` process.
//!
//! The instance starts `resources/railvib track --config - --run-id fmu-<pid>-<n>` as a child
//! process in initialization mode, at the first read of a calculated value or output or at
//! `exitInitializationMode` (with the parameters applied to the resources' config as
//! `--set`-style overrides, and the experiment's stop time as `motion.end_time`), plays the
//! vehicle side of the step protocol to it, and maps each `doStep` to one exchange: the
//! inputs become the [`WheelState`] of exchange k, the [`InterfaceForce`] answer becomes the
//! outputs. The track keeps its own run folder, MCAP log and ROS 2 telemetry.
//!
//! A `doStep` must be exactly one communication step long, at the next communication point:
//! other sizes are refused (an error status and a logged reason), since the protocol's
//! exchanges are of one fixed length.

use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::variables::{
    variables, Causality, Role, Start, VarType, Variable, WheelInput, WheelOutput, WHEEL_INPUTS,
    WHEEL_OUTPUTS,
};
use super::{RESOURCE_BINARY, RESOURCE_CONFIG};
use crate::config::motion::Motion;
use crate::config::RunConfig;
use crate::coupling::ipc::{remove_dead_nodes, IpcOptions, IpcVehicle};
use crate::coupling::messages::{ControlKind, InterfaceKind, WheelState};
use crate::coupling::{CouplingError, VehicleNode};

/// Severity of a message to the master's logger.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Information.
    Info,
    /// A warning.
    Warning,
    /// An error (the call returns an error status).
    Error,
}

/// The master's logger: (severity, message).
pub type Logger = Box<dyn Fn(Level, &str) + Send>;

/// Where the instance is in the FMI life cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After instantiate: parameters may be set.
    Instantiated,
    /// Between enter and exit initialization: the case is valid; the track starts when a
    /// calculated value or output is first read, or at exit.
    Initialization,
    /// Stepping.
    Step,
    /// After terminate.
    Terminated,
    /// After an error: only free (or get) is possible.
    Failed,
}

/// The parameters (variables of causality parameter).
#[derive(Debug, Clone)]
struct Params {
    interface: String,
    speed: f64,
    start_position: f64,
    run_folder: String,
    ros: bool,
    communication_step: f64,
}

/// A running track process and its protocol port.
struct Session {
    child: Child,
    port: IpcVehicle,
    kind: InterfaceKind,
    motion: Motion,
    offsets: Vec<f64>,
    /// Exchanges done.
    k: u64,
    /// Exchanges of the run.
    n: u64,
    /// Communication step [s].
    h: f64,
    /// The interface bodies at the current communication point (`axle`: what the track
    /// returned last).
    body: Vec<(f64, f64)>,
    /// Lines the track wrote to stderr, not yet logged.
    stderr: Arc<Mutex<Vec<String>>>,
    /// The thread reading them (joined once the track has ended).
    reader: Option<std::thread::JoinHandle<()>>,
    /// The run folder.
    dir: PathBuf,
}

static INSTANCES: AtomicU32 = AtomicU32::new(0);

/// How long terminate waits for the track to write its outputs and exit.
const EXIT_WAIT: Duration = Duration::from_secs(120);
/// How long free waits before it kills the track.
const FREE_WAIT: Duration = Duration::from_secs(2);

/// One FMU instance.
pub struct Slave {
    name: String,
    resources: PathBuf,
    text: String,
    vars: Vec<Variable>,
    n_wheels: usize,
    params: Params,
    inputs: Vec<[f64; WHEEL_INPUTS]>,
    /// Per wheel: z or vz was set since the last step (`axle` uses them then).
    state_set: Vec<bool>,
    outputs: Vec<[f64; WHEEL_OUTPUTS]>,
    static_load: Vec<f64>,
    static_z: Vec<f64>,
    track_dt: f64,
    substeps: i32,
    exchanges: i32,
    track_pid: i32,
    start_time: f64,
    stop_time: Option<f64>,
    phase: Phase,
    session: Option<Session>,
    logger: Logger,
}

/// A request to the keeper thread: a command to spawn and where to send the child.
type SpawnRequest = (Command, std::sync::mpsc::Sender<std::io::Result<Child>>);

/// Spawns `cmd` from one thread that lives as long as the master's process. The child's
/// `PR_SET_PDEATHSIG` fires when the *thread* that forked it ends, so a track started from a
/// master thread that ends (a worker of a thread pool) would die with that thread; from the
/// keeper it dies only with the process. The first call also pins this library in memory
/// (`RTLD_NODELETE`): masters unload an FMU's library after `freeInstance`, and the keeper's
/// code must stay mapped.
fn spawn_from_keeper(cmd: Command) -> std::io::Result<Child> {
    use std::sync::mpsc;
    static KEEPER: std::sync::OnceLock<Option<Mutex<mpsc::Sender<SpawnRequest>>>> =
        std::sync::OnceLock::new();
    let keeper = KEEPER.get_or_init(|| {
        pin_this_library();
        let (tx, rx) = mpsc::channel::<SpawnRequest>();
        std::thread::Builder::new()
            .name("railvib-fmu-keeper".into())
            .spawn(move || {
                for (mut cmd, reply) in rx {
                    let _ = reply.send(cmd.spawn());
                }
            })
            .ok()
            .map(|_| Mutex::new(tx))
    });
    let mut cmd = cmd;
    let Some(tx) = keeper else {
        return cmd.spawn();
    };
    let (reply, answer) = mpsc::channel();
    let sent = tx
        .lock()
        .map_err(|_| std::io::Error::other("the keeper thread's lock is poisoned"))?
        .send((cmd, reply));
    if sent.is_err() {
        return Err(std::io::Error::other("the keeper thread has gone"));
    }
    answer
        .recv()
        .map_err(|_| std::io::Error::other("the keeper thread did not answer"))?
}

/// Keeps the shared object holding this code loaded for the life of the process.
fn pin_this_library() {
    // SAFETY: dladdr reads the loader's tables for an address of this object; dlopen with
    // RTLD_NOLOAD only adds a reference (and the no-delete flag) to an object already loaded.
    unsafe {
        let mut info: libc::Dl_info = std::mem::zeroed();
        let here = pin_this_library as *const () as *const libc::c_void;
        if libc::dladdr(here, &mut info) != 0 && !info.dli_fname.is_null() {
            libc::dlopen(
                info.dli_fname,
                libc::RTLD_NOW | libc::RTLD_NOLOAD | libc::RTLD_NODELETE,
            );
        }
    }
}

/// The resources folder of an FMI 2 `fmuResourceLocation` (a `file:` URI) or an FMI 3
/// `resourcePath` (a path).
pub fn resource_dir(location: &str) -> Result<PathBuf, String> {
    let path = if let Some(rest) = location.strip_prefix("file://") {
        // file:///abs/path or file://localhost/abs/path
        let rest = rest.strip_prefix("localhost").unwrap_or(rest);
        percent_decode(rest)?
    } else if let Some(rest) = location.strip_prefix("file:") {
        percent_decode(rest)?
    } else {
        location.to_string()
    };
    if path.is_empty() {
        return Err("the resource location is empty".into());
    }
    Ok(PathBuf::from(path))
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape in the resource location {s:?}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("the resource location {s:?} is not UTF-8"))
}

impl Slave {
    /// Instantiates: reads and validates `resources/config.toml` and checks that
    /// `resources/railvib` is there. `name` is the instance name.
    pub fn new(name: &str, resources: &Path, logger: Logger) -> Result<Self, String> {
        let cfg_path = resources.join(RESOURCE_CONFIG);
        let text = std::fs::read_to_string(&cfg_path).map_err(|e| {
            format!(
                "cannot read the FMU's config {}: {e} (is the FMU unpacked whole?)",
                cfg_path.display()
            )
        })?;
        let bin = resources.join(RESOURCE_BINARY);
        match std::fs::metadata(&bin) {
            Ok(m) if m.is_file() => {
                // Unzipping often drops the mode bits (Python's zipfile does): make the
                // program executable again.
                use std::os::unix::fs::PermissionsExt as _;
                if m.permissions().mode() & 0o100 == 0 {
                    let mut p = m.permissions();
                    p.set_mode(p.mode() | 0o755);
                    std::fs::set_permissions(&bin, p).map_err(|e| {
                        format!(
                            "{} is not executable and cannot be made so: {e}",
                            bin.display()
                        )
                    })?;
                }
            }
            Ok(_) => return Err(format!("{} is not a file", bin.display())),
            Err(e) => {
                return Err(format!(
                    "cannot find the track program {}: {e} (is the FMU unpacked whole?)",
                    bin.display()
                ))
            }
        }
        let base = RunConfig::from_toml_with_overrides(&text, &cfg_path.display().to_string(), &[])
            .map_err(|e| format!("the FMU's config is invalid: {e}"))?;
        let vars = variables(&base);
        let vehicle = crate::vehicle::build(&base);
        let n_wheels = vehicle.n_wheels();
        let mut inputs = vec![[0.0; WHEEL_INPUTS]; n_wheels];
        for v in &vars {
            if let (Role::In(i, k), Some(Start::Real(x))) = (v.role, &v.start) {
                inputs[i][k as usize] = *x;
            }
        }
        let loads = vehicle.static_wheel_loads();
        let params = Params {
            interface: InterfaceKind::from(base.coupling.interface)
                .name()
                .to_string(),
            speed: base.motion.speed,
            start_position: base.start_x(),
            run_folder: String::new(),
            ros: base.telemetry.ros.enabled,
            communication_step: base.coupling.communication_step,
        };
        let mut outputs = vec![[0.0; WHEEL_OUTPUTS]; n_wheels];
        for (i, o) in outputs.iter_mut().enumerate() {
            o[WheelOutput::Force as usize] = loads[i];
            o[WheelOutput::ForceEnd as usize] = loads[i];
            o[WheelOutput::InContact as usize] = 1.0;
        }
        Ok(Self {
            name: name.to_string(),
            resources: resources.to_path_buf(),
            text,
            vars,
            n_wheels,
            params,
            inputs,
            state_set: vec![false; n_wheels],
            outputs,
            static_load: loads,
            static_z: vec![0.0; n_wheels],
            track_dt: 0.0,
            substeps: 0,
            exchanges: 0,
            track_pid: 0,
            start_time: 0.0,
            stop_time: None,
            phase: Phase::Instantiated,
            session: None,
            logger,
        })
    }

    /// The life-cycle phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Logs `msg` to the master.
    pub fn log(&self, level: Level, msg: &str) {
        (self.logger)(level, &format!("{}: {msg}", self.name));
    }

    /// Logs a refused call that leaves the run as it was, and returns the message.
    fn refuse(&self, msg: String) -> String {
        self.log(Level::Error, &msg);
        msg
    }

    /// Logs an error, enters [`Phase::Failed`] during a run, and returns the message.
    fn fail(&mut self, msg: String) -> String {
        self.drain_stderr(Level::Error);
        self.log(Level::Error, &msg);
        if matches!(self.phase, Phase::Initialization | Phase::Step) {
            self.phase = Phase::Failed;
        }
        msg
    }

    fn drain_stderr(&self, level: Level) {
        if let Some(s) = &self.session {
            self.log_track_lines(&s.stderr, level);
        }
    }

    /// Logs (and forgets) the lines the track wrote to stderr so far.
    fn log_track_lines(&self, lines: &Mutex<Vec<String>>, level: Level) {
        let taken = lines
            .lock()
            .map(|mut l| std::mem::take(&mut *l))
            .unwrap_or_default();
        for l in taken {
            self.log(level, &format!("track: {l}"));
        }
    }

    fn var(&self, vr: u32) -> Result<&Variable, String> {
        self.vars
            .iter()
            .find(|v| v.vr == vr)
            .ok_or_else(|| format!("no variable has value reference {vr}"))
    }

    /// The variable of `vr` checked for type `ty`, for setting; refuses what cannot be set now.
    fn settable(&self, vr: u32, ty: VarType) -> Result<Role, String> {
        let v = self.var(vr)?;
        if v.ty != ty {
            return Err(format!("{} is a {:?} variable, not {ty:?}", v.name, v.ty));
        }
        match v.causality {
            Causality::Input => Ok(v.role),
            Causality::Parameter
                if self.phase == Phase::Instantiated
                    || (self.phase == Phase::Initialization && self.session.is_none()) =>
            {
                Ok(v.role)
            }
            Causality::Parameter => Err(format!(
                "cannot set the parameter `{}` now: the track process has started with its value (at the first read of a calculated value or output, or at exitInitializationMode); set it before",
                v.name
            )),
            _ => Err(format!(
                "cannot set `{}`: it is {}",
                v.name,
                match v.causality {
                    Causality::Output => "an output",
                    Causality::CalculatedParameter => "a calculated parameter",
                    _ => "the independent variable",
                }
            )),
        }
    }

    /// Sets a real.
    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<(), String> {
        let r = self
            .settable(vr, VarType::Real)
            .map_err(|e| self.refuse(e))?;
        if !x.is_finite() {
            let name = self.var(vr).map(|v| v.name.clone()).unwrap_or_default();
            return Err(self.refuse(format!("`{name}` = {x} is not finite")));
        }
        match r {
            Role::In(i, k) => {
                self.inputs[i][k as usize] = x;
                if matches!(k, WheelInput::Z | WheelInput::Vz) {
                    self.state_set[i] = true;
                }
            }
            Role::Speed => self.params.speed = x,
            Role::StartPosition => self.params.start_position = x,
            Role::CommunicationStep => self.params.communication_step = x,
            _ => return Err(self.refuse(format!("value reference {vr} cannot be set"))),
        }
        Ok(())
    }

    /// Sets a boolean.
    pub fn set_boolean(&mut self, vr: u32, x: bool) -> Result<(), String> {
        match self
            .settable(vr, VarType::Boolean)
            .map_err(|e| self.refuse(e))?
        {
            Role::Ros => self.params.ros = x,
            _ => return Err(self.refuse(format!("value reference {vr} cannot be set"))),
        }
        Ok(())
    }

    /// Sets an integer (there is no settable one).
    pub fn set_integer(&mut self, vr: u32, _x: i32) -> Result<(), String> {
        self.settable(vr, VarType::Integer)
            .map_err(|e| self.refuse(e))?;
        Err(self.refuse(format!("value reference {vr} cannot be set")))
    }

    /// Sets a string.
    pub fn set_string(&mut self, vr: u32, x: &str) -> Result<(), String> {
        match self
            .settable(vr, VarType::String)
            .map_err(|e| self.refuse(e))?
        {
            Role::Interface => self.params.interface = x.to_string(),
            Role::RunFolder => self.params.run_folder = x.to_string(),
            _ => return Err(self.refuse(format!("value reference {vr} cannot be set"))),
        }
        Ok(())
    }

    fn gettable(&mut self, vr: u32, ty: VarType) -> Result<Role, String> {
        let v = self.var(vr).map_err(|e| self.refuse(e))?;
        if v.ty != ty {
            let e = format!("{} is a {:?} variable, not {ty:?}", v.name, v.ty);
            return Err(self.refuse(e));
        }
        let role = v.role;
        if matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) {
            self.ensure_started()?;
        }
        Ok(role)
    }

    /// Gets a real.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        Ok(match self.gettable(vr, VarType::Real)? {
            Role::Time => self.time(),
            Role::Speed => self.params.speed,
            Role::StartPosition => self.params.start_position,
            Role::CommunicationStep => self.params.communication_step,
            Role::TrackDt => self.track_dt,
            Role::In(i, k) => self.inputs[i][k as usize],
            Role::Out(i, k) => self.outputs[i][k as usize],
            Role::StaticLoad(i) => self.static_load[i],
            Role::StaticZ(i) => self.static_z[i],
            _ => return Err(format!("value reference {vr} is not a real")),
        })
    }

    /// Gets a boolean.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        Ok(match self.gettable(vr, VarType::Boolean)? {
            Role::Ros => self.params.ros,
            Role::Out(i, k) => self.outputs[i][k as usize] != 0.0,
            _ => return Err(format!("value reference {vr} is not a boolean")),
        })
    }

    /// Gets an integer.
    pub fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        Ok(match self.gettable(vr, VarType::Integer)? {
            Role::Substeps => self.substeps,
            Role::Exchanges => self.exchanges,
            Role::TrackPid => self.track_pid,
            _ => return Err(format!("value reference {vr} is not an integer")),
        })
    }

    /// Gets a string.
    pub fn get_string(&mut self, vr: u32) -> Result<String, String> {
        Ok(match self.gettable(vr, VarType::String)? {
            Role::Interface => self.params.interface.clone(),
            Role::RunFolder => self.params.run_folder.clone(),
            _ => return Err(format!("value reference {vr} is not a string")),
        })
    }

    /// The current communication point [s].
    fn time(&self) -> f64 {
        match &self.session {
            Some(s) => self.start_time + s.k as f64 * s.h,
            None => self.start_time,
        }
    }

    /// The case with the parameters and the experiment applied, validated.
    fn resolved(&self, stop: Option<f64>) -> Result<RunConfig, String> {
        let p = &self.params;
        let mut set = vec![
            format!("coupling.interface={:?}", p.interface),
            format!("motion.speed={:?}", p.speed),
            format!("motion.start_x={:?}", p.start_position),
            format!("coupling.communication_step={:?}", p.communication_step),
            format!("telemetry.ros.enabled={}", p.ros),
        ];
        if let Some(stop) = stop {
            set.push(format!("motion.end_time={:?}", stop - self.start_time));
        }
        let cfg = RunConfig::from_toml_with_overrides(
            &self.text,
            &format!(
                "{} with the FMU's parameters",
                self.resources.join(RESOURCE_CONFIG).display()
            ),
            &set,
        )
        .map_err(|e| format!("the parameters make an invalid case: {e}"))?;
        crate::coupling::TrackNode::check_model(&cfg)
            .map_err(|e| format!("the parameters make an invalid case: {e}"))?;
        let v = crate::vehicle::build(&cfg);
        if v.n_wheels() != self.n_wheels {
            return Err(format!(
                "the case has {} wheels, the FMU was built for {}",
                v.n_wheels(),
                self.n_wheels
            ));
        }
        Ok(cfg)
    }

    /// `enterInitializationMode`: takes the experiment (start time, and the stop time as
    /// `motion.end_time` when the master gives one) and refuses a case the parameters make
    /// invalid. The track starts later ([`ensure_started`](Self::ensure_started)); the static
    /// loads and displacements are available from then.
    pub fn enter_initialization(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        if self.phase != Phase::Instantiated {
            return Err(self.fail(format!(
                "enterInitializationMode in phase {:?}; it follows instantiate",
                self.phase
            )));
        }
        if !start.is_finite() || stop.is_some_and(|s| s.is_nan() || s <= start) {
            return Err(self.fail(format!(
                "the experiment runs from {start} to {stop:?} s; the stop time must come after the start time"
            )));
        }
        self.start_time = start;
        self.stop_time = stop;
        // Refuse a bad case here already; the track starts when it is first needed.
        self.resolved(stop).map_err(|e| self.fail(e))?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// Starts the track (once, in initialization mode) with the parameters as they are now.
    fn ensure_started(&mut self) -> Result<(), String> {
        if self.phase != Phase::Initialization || self.session.is_some() {
            return Ok(());
        }
        let cfg = self.resolved(self.stop_time).map_err(|e| self.fail(e))?;
        match self.start_track(&cfg) {
            Ok(()) => Ok(()),
            Err(e) => {
                let e = self.fail(e);
                let _ = self.shutdown(false);
                Err(e)
            }
        }
    }

    fn start_track(&mut self, cfg: &RunConfig) -> Result<(), String> {
        let n = INSTANCES.fetch_add(1, Ordering::Relaxed);
        let run_id = format!("fmu-{}-{n}", std::process::id());
        let dir = if self.params.run_folder.is_empty() {
            let mut c = cfg.clone();
            c.name = format!("{}-fmu", cfg.name);
            crate::run::default_run_dir(&c)
        } else {
            PathBuf::from(&self.params.run_folder)
        };
        let bin = self.resources.join(RESOURCE_BINARY);
        let mut cmd = Command::new(&bin);
        cmd.args([
            // --force: a master reruns into the folder it was given.
            "track", "--config", "-", "--run-id", &run_id, "--quiet", "--force", "--out",
        ])
        .arg(&dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        // SAFETY: prctl and getppid are async-signal-safe; nothing else runs in the child
        // before exec.
        unsafe {
            let parent = libc::getpid();
            cmd.pre_exec(move || {
                // The track ends with the master (SIGTERM: it stops cleanly and marks its run
                // folder), and at once if the master is already gone.
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                if libc::getppid() != parent {
                    libc::raise(libc::SIGTERM);
                }
                Ok(())
            });
        }
        let mut child = spawn_from_keeper(cmd)
            .map_err(|e| format!("cannot start the track program {}: {e}", bin.display()))?;
        if let Some(mut stdin) = child.stdin.take() {
            use std::io::Write as _;
            let text = cfg.to_toml();
            if let Err(e) = stdin.write_all(text.as_bytes()) {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("cannot pass the config to the track: {e}"));
            }
        }
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let mut reader = None;
        if let Some(err) = child.stderr.take() {
            let sink = Arc::clone(&stderr);
            reader = std::thread::Builder::new()
                .name("railvib-fmu-stderr".into())
                .spawn(move || {
                    for line in BufReader::new(err).lines().map_while(Result::ok) {
                        if let Ok(mut l) = sink.lock() {
                            l.push(line);
                        }
                    }
                })
                .ok();
        }
        self.track_pid = child.id() as i32;
        let opts = IpcOptions::from_config(&cfg.coupling, &run_id);
        let port = match IpcVehicle::open(&opts, Arc::new(AtomicBool::new(false))) {
            Ok(p) => p,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("cannot open the step protocol's services: {e}"));
            }
        };
        let mut node = VehicleNode::new(cfg);
        let hello = node.hello();
        let offsets: Vec<f64> = node.vehicle().wheel_offsets().to_vec();
        let motion = *node.motion();
        let kind = node.interface_kind();
        self.session = Some(Session {
            child,
            port,
            kind,
            motion,
            offsets,
            k: 0,
            n: 0,
            h: 0.0,
            body: vec![(0.0, 0.0); self.n_wheels],
            stderr,
            reader,
            dir,
        });
        let Some(s) = self.session.as_mut() else {
            return Err("no session".into());
        };
        let child = &mut s.child;
        let welcome = s
            .port
            .handshake_with(hello, || match child.try_wait() {
                Ok(Some(st)) => Err(CouplingError::Transport(format!(
                    "the track process exited ({st}) before it answered"
                ))),
                _ => Ok(()),
            })
            .map_err(|e| format!("the track did not take the FMU's vehicle: {e}"))?;
        node.start(&welcome)
            .map_err(|e| format!("the track did not take the FMU's vehicle: {e}"))?;
        s.n = node.n_steps();
        s.h = node.communication_step();
        if node.track_substeps() > 1 && cfg.coupling.wait == crate::config::WaitStrategy::Hybrid {
            // As railvib's own vehicle: each answer is a whole interval of track steps away, so
            // sleep on the event rather than spin on a CPU the rail threads need.
            s.port.set_spin(Duration::ZERO);
        }
        for i in 0..self.n_wheels {
            s.body[i] = (welcome.static_z[i], 0.0);
            self.static_z[i] = welcome.static_z[i];
            let o = &mut self.outputs[i];
            o[WheelOutput::RailZ as usize] = welcome.static_z[i];
            o[WheelOutput::BodyZ as usize] = welcome.static_z[i];
            o[WheelOutput::X as usize] = motion.position(0.0) + s.offsets[i];
        }
        self.track_dt = welcome.dt;
        self.substeps = welcome.substeps as i32;
        self.exchanges = i32::try_from(welcome.n_steps).unwrap_or(i32::MAX);
        let msg = format!(
            "track pid {} on services railvib/{run_id}/, run folder {}: {} exchanges of {} s ({} solver steps of {} s each)",
            self.track_pid,
            s.dir.display(),
            s.n,
            s.h,
            welcome.substeps,
            welcome.dt
        );
        self.log(Level::Info, &msg);
        Ok(())
    }

    /// `exitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        if self.phase != Phase::Initialization {
            return Err(self.fail(format!(
                "exitInitializationMode in phase {:?}; it follows enterInitializationMode",
                self.phase
            )));
        }
        self.ensure_started()?;
        self.phase = Phase::Step;
        Ok(())
    }

    /// `doStep` from `t` over `step`: one exchange with the track.
    pub fn do_step(&mut self, t: f64, step: f64) -> Result<(), String> {
        if self.phase != Phase::Step {
            return Err(self.fail(format!(
                "doStep in phase {:?}; it follows exitInitializationMode",
                self.phase
            )));
        }
        let r = self.exchange(t, step);
        r.map_err(|e| {
            let e = self.fail(e);
            let _ = self.shutdown(false);
            e
        })
    }

    fn exchange(&mut self, t: f64, step: f64) -> Result<(), String> {
        let nw = self.n_wheels;
        let start = self.start_time;
        let Some(s) = self.session.as_mut() else {
            return Err("no track process".into());
        };
        if (step - s.h).abs() > 1e-9 * s.h {
            return Err(format!(
                "doStep over {step} s: this FMU steps by its communication step {} s only (the parameter communication_step); set the master's step size to it",
                s.h
            ));
        }
        let expect = start + s.k as f64 * s.h;
        if (t - expect).abs() > 1e-6 * s.h {
            return Err(format!(
                "doStep at {t} s: the next communication point is {expect} s (steps cannot be repeated or skipped)"
            ));
        }
        if s.k >= s.n {
            return Err(format!(
                "doStep at {t} s: the run has {} communication steps (to its stop time {} s); give the experiment's stop time at enterInitializationMode",
                s.n,
                start + s.n as f64 * s.h
            ));
        }
        let k = s.k;
        let tk = k as f64 * s.h;
        let x = s.motion.position(tk);
        let mut ws = WheelState {
            step: k,
            time: tk,
            n_wheels: nw as u32,
            speed: s.motion.velocity(tk),
            acceleration: s.motion.acceleration(tk),
            ..WheelState::default()
        };
        for i in 0..nw {
            let inp = &self.inputs[i];
            ws.x[i] = x + s.offsets[i];
            let (z, vz) = match s.kind {
                InterfaceKind::Contact => {
                    (inp[WheelInput::Z as usize], inp[WheelInput::Vz as usize])
                }
                // The state the master took its force at, if it says; else the wheel as
                // the track returned it.
                InterfaceKind::Axle if self.state_set[i] => {
                    (inp[WheelInput::Z as usize], inp[WheelInput::Vz as usize])
                }
                InterfaceKind::Axle => s.body[i],
            };
            self.state_set[i] = false;
            ws.z[i] = z;
            ws.vz[i] = vz;
            ws.applied_force[i] = inp[WheelInput::AppliedForce as usize];
            ws.applied_stiffness[i] = inp[WheelInput::AppliedStiffness as usize];
            ws.applied_damping[i] = inp[WheelInput::AppliedDamping as usize];
        }
        s.port
            .send_wheel_state(&ws)
            .map_err(|e| format!("exchange {k}: {e}"))?;
        let f = s
            .port
            .receive_force(k)
            .map_err(|e| format!("exchange {k}: {e}"))?;
        if f.step != k {
            return Err(format!(
                "exchange {k}: the track answered exchange {}",
                f.step
            ));
        }
        s.k += 1;
        let x_end = s.motion.position(s.k as f64 * s.h);
        for i in 0..nw {
            s.body[i] = (f.z_body[i], f.vz_body[i]);
            let o = &mut self.outputs[i];
            o[WheelOutput::Force as usize] = f.force[i];
            o[WheelOutput::ForceEnd as usize] = f.force_end[i];
            o[WheelOutput::RailZ as usize] = f.z_rail[i];
            o[WheelOutput::RailVz as usize] = f.vz_rail[i];
            o[WheelOutput::InContact as usize] = if f.in_contact[i] != 0 { 1.0 } else { 0.0 };
            o[WheelOutput::BodyZ as usize] = f.z_body[i];
            o[WheelOutput::BodyVz as usize] = f.vz_body[i];
            o[WheelOutput::X as usize] = x_end + s.offsets[i];
        }
        Ok(())
    }

    /// `terminate`: ends the run (finish after the last step, else an interruption the
    /// track records) and waits for the track to write its outputs and exit.
    pub fn terminate(&mut self) -> Result<(), String> {
        match self.phase {
            Phase::Initialization | Phase::Step | Phase::Failed => {}
            p => {
                return Err(self.fail(format!(
                    "terminate in phase {p:?}; it follows initialization"
                )))
            }
        }
        let ok = self.shutdown(true);
        self.phase = Phase::Terminated;
        ok
    }

    /// Says the protocol's end (finish when all exchanges are done, else an interruption),
    /// waits for the track (`EXIT_WAIT` if `patient`, else `FREE_WAIT`, then kills it), and
    /// frees the port.
    fn shutdown(&mut self, patient: bool) -> Result<(), String> {
        let Some(mut s) = self.session.take() else {
            return Ok(());
        };
        let mut result = Ok(());
        if s.k == s.n && s.n > 0 && self.phase != Phase::Failed {
            if let Err(e) = s.port.finish(s.n) {
                result = Err(format!("the track did not confirm the finish: {e}"));
            }
        } else {
            let why = format!(
                "the FMU instance ended after {} of {} communication steps",
                s.k, s.n
            );
            s.port.stop(ControlKind::Interrupted, s.k, &why);
            if s.k < s.n && self.phase == Phase::Step {
                self.log(
                    Level::Warning,
                    &format!(
                        "{why}: the track marks its run folder {} incomplete",
                        s.dir.display()
                    ),
                );
            }
        }
        let wait = if patient { EXIT_WAIT } else { FREE_WAIT };
        let t0 = Instant::now();
        let status = loop {
            match s.child.try_wait() {
                Ok(Some(st)) => break Some(st),
                Ok(None) if t0.elapsed() < wait => std::thread::sleep(Duration::from_millis(5)),
                _ => break None,
            }
        };
        drop(s.port);
        match status {
            Some(st) if st.success() => {}
            Some(st) => {
                if result.is_ok() && s.k == s.n {
                    result = Err(format!("the track process ended with {st}"));
                }
            }
            None => {
                let _ = s.child.kill();
                let _ = s.child.wait();
                remove_dead_nodes();
                result = Err(format!(
                    "the track process did not end within {} s; it was killed",
                    wait.as_secs()
                ));
            }
        }
        // The track has ended, so its stderr is closed: the reader finishes now (and no thread
        // of this library outlives the instance).
        if let Some(r) = s.reader.take() {
            let _ = r.join();
        }
        let level = if result.is_ok() {
            Level::Info
        } else {
            Level::Error
        };
        self.log_track_lines(&s.stderr, level);
        if let Err(e) = &result {
            self.log(Level::Error, e);
        }
        result
    }
}

impl Drop for Slave {
    /// `freeInstance`: no child process and no shared memory stay behind.
    fn drop(&mut self) {
        let _ = self.shutdown(false);
    }
}

#[cfg(test)]
mod tests {
    use super::resource_dir;
    use std::path::PathBuf;

    #[test]
    fn resource_locations_of_both_standards_become_paths() {
        // FMI 3: a path; FMI 2: a file URI (FMPy's `Path.as_uri()`), percent-encoded.
        assert_eq!(
            resource_dir("/tmp/x/resources/").unwrap(),
            PathBuf::from("/tmp/x/resources/")
        );
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            resource_dir("file://localhost/tmp/r").unwrap(),
            PathBuf::from("/tmp/r")
        );
        assert_eq!(
            resource_dir("file:/tmp/r").unwrap(),
            PathBuf::from("/tmp/r")
        );
        assert!(resource_dir("file:///tmp/%zz").is_err());
        assert!(resource_dir("").is_err());
    }
}
