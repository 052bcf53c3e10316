//! `railvib` command line: thin wrapper over the library. The arguments are in [`cli`]; here
//! `main` hands each subcommand to its `cmd_*` function, which returns the exit status.

mod cli;
mod launch;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use railvib::config::{RunConfig, TrackModelKind, TransportKind};
use railvib::coupling::in_process::RunEnd;
use railvib::coupling::ipc::{service_name, IpcOptions};
use railvib::coupling::messages::PROTOCOL_VERSION;
use railvib::coupling::track_node::TrackNode;
use railvib::error::{CouplingError, RunError};
use railvib::output::compare::RunData;
use railvib::output::run_folder::prepare_out_folder;
use railvib::output::OutputError;
use railvib::run::{default_run_dir, execute, Progress, Simulated};

use cli::{
    without_ros, CantileverArgs, CaseArgs, CasesArgs, Cli, Command, CompareArgs, ContactArgs,
    EnergyArgs, FmiArg, FmuArgs, InspectArgs, ManArgs, MeshArgs, ReceptanceArgs, RunArgs,
    StudyArgs, TrackArgs, VehicleArgs, VehicleSource,
};

/// A command-line argument that is out of range or inconsistent: exit status 2, like a clap
/// usage error or a config error.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Usage(String);

/// `return Err(Usage(format!(…)).into())`.
macro_rules! usage {
    ($($t:tt)*) => {
        return Err(Usage(format!($($t)*)).into())
    };
}

/// The exit status of a failed command: 2 for a usage or config error (the command line or
/// the config must change), 1 for a runtime failure (the same command may work on another
/// machine, folder or day). An interruption returns 130 as an `Ok` status, not as an error.
fn exit_code(e: &anyhow::Error) -> i32 {
    use railvib::error::{StaticSolveError, TrackError};
    use railvib::track::plane::track::PlaneError;
    // A stiffness that cannot be factorised (not the assembly itself) is the config's doing,
    // as are a plane geometry that cannot be meshed or folds an element and a pad that cannot
    // reach its stiffness: each message names the fields to change.
    let static_cfg = |e: &StaticSolveError| !matches!(e, StaticSolveError::Assembly(_));
    let plane_cfg = |e: &PlaneError| {
        matches!(
            e,
            PlaneError::Mesh(_) | PlaneError::Element(_) | PlaneError::PadStiffness { .. }
        )
    };
    let newmark_cfg = |e: &railvib::integrate::banded::BandedError| {
        matches!(
            e,
            railvib::integrate::banded::BandedError::NotPositiveDefinite { .. }
        )
    };
    let track_cfg = |e: &TrackError| match e {
        TrackError::Config(_) => true,
        TrackError::Static(s) => static_cfg(s),
        TrackError::Plane(p) => plane_cfg(p),
        TrackError::Newmark(b) => newmark_cfg(b),
        _ => false,
    };
    let config = |c: &(dyn std::error::Error + 'static)| {
        c.is::<Usage>()
            || c.is::<railvib::config::ConfigError>()
            || c.downcast_ref::<RunError>().is_some_and(|e| match e {
                RunError::Config(_) => true,
                RunError::Static(s) => static_cfg(s),
                RunError::Plane(p) => plane_cfg(p),
                RunError::Newmark(b) => newmark_cfg(b),
                _ => false,
            })
            || c.downcast_ref::<TrackError>().is_some_and(track_cfg)
            || c.downcast_ref::<StaticSolveError>().is_some_and(static_cfg)
            || c.downcast_ref::<PlaneError>().is_some_and(plane_cfg)
            || matches!(
                c.downcast_ref::<CouplingError>(),
                Some(CouplingError::Model(t)) if track_cfg(t)
            )
            || matches!(
                c.downcast_ref::<railvib::study::StudyError>(),
                Some(
                    railvib::study::StudyError::Folder { .. }
                        | railvib::study::StudyError::Config { .. }
                )
            )
            || c.downcast_ref::<OutputError>()
                .is_some_and(OutputError::is_usage)
    };
    if e.chain().any(config) {
        2
    } else {
        1
    }
}

/// The error and its causes on one line, each cause once: a message that already quotes its
/// cause (`cannot write x: Read-only file system (os error 30)`) is not followed by it again.
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

/// `railvib --version`: the crate version and the git commit of the build (`build.rs`), e.g.
/// `railvib 0.1.0 (git 54fb42e)`; the same two are in every `summary.json`.
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (git ",
    env!("RAILVIB_GIT_COMMIT"),
    ")"
);

/// The command line, with [`VERSION`] as the version clap prints.
fn parse_cli() -> Cli {
    use clap::{CommandFactory, FromArgMatches};
    let matches = Cli::command().version(VERSION).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

/// Parses the command line, runs the command and exits with its status; an error is printed
/// on one line and exits with [`exit_code`] (2 usage or config, 1 runtime).
fn main() {
    let cli = parse_cli();
    let who = match cli.command {
        Command::Track(_) => "railvib track",
        Command::Vehicle(_) => "railvib vehicle",
        _ => "railvib",
    };
    match real_main(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("{who}: error: {}", error_line(&e));
            std::process::exit(exit_code(&e));
        }
    }
}

/// Runs the command; returns the exit status.
fn real_main(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Run(args) => cmd_run(args),
        Command::Track(args) => cmd_track(args),
        Command::Vehicle(args) => cmd_vehicle(args),
        Command::Receptance(args) => cmd_receptance(args),
        Command::Mesh(args) => cmd_mesh(args),
        Command::Contact(args) => cmd_contact(args),
        Command::Config(case) => cmd_config(case),
        Command::Energy(args) => cmd_energy(args),
        Command::Compare(args) => cmd_compare(args),
        Command::Inspect(args) => cmd_inspect(args),
        Command::Fmu(args) => cmd_fmu(args),
        Command::Cantilever(args) => cmd_cantilever(args),
        Command::Study(args) => cmd_study(args),
        Command::Cases(args) => cmd_cases(args),
        Command::Completions(args) => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(args.shell, &mut cmd, "railvib", &mut std::io::stdout());
            Ok(0)
        }
        Command::Man(args) => cmd_man(args),
    }
}

/// `railvib cases`: the embedded launch configs, or one's TOML.
fn cmd_cases(args: CasesArgs) -> Result<i32> {
    use railvib::config::cases;
    if let Some(name) = args.name {
        match cases::text(&name) {
            Some(t) => print!("{t}"),
            None => usage!(
                "no case `{name}`; `railvib cases` lists them ({} cases)",
                cases::CASES.len()
            ),
        }
        return Ok(0);
    }
    let width = cases::CASES.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (name, text) in cases::CASES {
        println!("{name:<width$}  {}", cases::description(text));
    }
    Ok(0)
}

/// `railvib man`: a roff page per command, from the same definitions as `--help`.
fn cmd_man(args: ManArgs) -> Result<i32> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let cmd = <Cli as clap::CommandFactory>::command();
    clap_mangen::generate_to(cmd, &args.out)
        .with_context(|| format!("cannot write the man pages into {}", args.out.display()))?;
    eprintln!("railvib man: pages written to {}", args.out.display());
    Ok(0)
}

// ---------------------------------------------------------------------------------------------
// Helpers shared by the commands
// ---------------------------------------------------------------------------------------------

/// The default folder of a non-run command: runs/<name>-<tag>-<UTC time>.
fn tagged_run_dir(cfg: &RunConfig, tag: &str) -> PathBuf {
    let mut c = cfg.clone();
    c.name = format!("{}-{tag}", cfg.name);
    default_run_dir(&c)
}

/// The library's [`Progress`] for people: an indicatif bar on a terminal; elsewhere (a batch
/// log, a pipe) a line every 5 % or 60 s, whichever comes first; nothing when quiet.
enum Bar {
    /// A terminal bar (hidden when quiet).
    Terminal(ProgressBar),
    /// Progress lines on a non-terminal stderr.
    Lines(Mutex<ProgressLines>),
}

/// State of the progress lines.
struct ProgressLines {
    unit: String,
    total: u64,
    t0: Instant,
    /// Next percentage to print at.
    next_percent: u64,
    /// Time of the last line.
    last: Instant,
}

/// Percent steps between progress lines off a terminal.
const LINE_PERCENT: u64 = 5;
/// Longest silence between progress lines off a terminal.
const LINE_INTERVAL: Duration = Duration::from_secs(60);

impl ProgressLines {
    fn update(&mut self, done: u64) {
        if self.total == 0 {
            return;
        }
        let percent = done.min(self.total) * 100 / self.total;
        if percent < self.next_percent && self.last.elapsed() < LINE_INTERVAL {
            return;
        }
        let elapsed = self.t0.elapsed().as_secs_f64();
        let left = if done > 0 {
            format!(
                ", about {:.0} s left",
                elapsed * (self.total - done.min(self.total)) as f64 / done as f64
            )
        } else {
            String::new()
        };
        eprintln!(
            "railvib: {percent:>3} % ({done}/{} {}) after {elapsed:.0} s{left}",
            self.total, self.unit
        );
        self.next_percent = (percent / LINE_PERCENT + 1) * LINE_PERCENT;
        self.last = Instant::now();
    }
}

impl Progress for Bar {
    fn start(&self, total: u64) {
        match self {
            Bar::Terminal(b) => b.set_length(total),
            Bar::Lines(l) => {
                let mut l = l.lock().unwrap_or_else(|p| p.into_inner());
                l.total = total;
                l.t0 = Instant::now();
                l.last = l.t0;
            }
        }
    }
    fn update(&self, done: u64) {
        match self {
            Bar::Terminal(b) => b.set_position(done),
            Bar::Lines(l) => l.lock().unwrap_or_else(|p| p.into_inner()).update(done),
        }
    }
    fn finish(&self) {
        if let Bar::Terminal(b) = self {
            b.finish_and_clear();
        }
    }
}

/// Progress counting `unit` ("steps", "frequencies"): see [`Bar`].
fn progress_bar(quiet: bool, unit: &str) -> Bar {
    if quiet {
        return Bar::Terminal(ProgressBar::hidden());
    }
    if !std::io::stderr().is_terminal() {
        let now = Instant::now();
        return Bar::Lines(Mutex::new(ProgressLines {
            unit: unit.to_string(),
            total: 0,
            t0: now,
            next_percent: LINE_PERCENT,
            last: now,
        }));
    }
    let b = ProgressBar::new(0);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit} ({{eta}} left)"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    Bar::Terminal(b)
}

/// True for an interruption (SIGINT/SIGTERM) during the handshake: nothing ran, exit 130.
fn interrupted_before_start(e: &RunError) -> bool {
    matches!(e, RunError::Coupling(CouplingError::Interrupted { .. }))
}

/// A flag raised by SIGINT, SIGTERM or SIGHUP.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupt);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;
    Ok(interrupt)
}

/// For a node started by `railvib run` (its pid in the environment): the node gets SIGTERM
/// (and so stops as interrupted) when the launcher dies, and fails at once if the launcher is
/// gone already. Returns whether the node was started by a launcher.
fn adopt_launcher(role: &str) -> Result<bool> {
    let Some(parent) = railvib::platform::pid_from_env(railvib::platform::PARENT_PID_ENV) else {
        return Ok(false);
    };
    let alive = railvib::platform::die_with_parent(parent)
        .with_context(|| format!("cannot tie the {role} process to its launcher"))?;
    if !alive {
        anyhow::bail!(
            "the railvib run process (pid {parent}) that started this {role} process has exited"
        );
    }
    Ok(true)
}

/// Prints the run's key figures; returns the exit status (130 if interrupted).
fn report(cfg: &RunConfig, dir: &Path, sim: &Simulated, quiet: bool) -> i32 {
    let s = &sim.summary;
    if !quiet {
        println!("railvib: case {} → {}", cfg.name, dir.display());
        println!(
            "  {} steps of {:.4e} s (stable limit {:.4e} s), {} DOFs, {} thread(s), {} kernel, {}",
            s.run.steps,
            s.run.time_step,
            s.run.stable_time_step,
            s.run.track.dofs,
            s.run.track.threads,
            s.run.track.kernel,
            s.run.transport
        );
        println!(
            "  wall {:.2} s (+{:.2} s set-up), real-time factor {:.4}; window {:.3}–{:.3} s at {:.2} m/s, sleeper passing {:.1} Hz",
            s.run.wall_time,
            s.run.setup_time,
            s.run.real_time_factor,
            s.run.analysis_window[0],
            s.run.analysis_window[1],
            s.run.speed_in_window,
            s.run.sleeper_passing_frequency,
        );
        let reached_window = s.run.simulated_time > s.run.analysis_window[0];
        if !reached_window {
            println!(
                "  the run stopped at {:.4} s, before the analysis window: no window figures",
                s.run.simulated_time
            );
        }
        for w in s.wheels.iter().filter(|_| reached_window) {
            let cf = &w.contact_force;
            let name = if w.label.is_empty() {
                "contact force".to_string()
            } else {
                format!("{} wheel: contact force", w.label)
            };
            println!(
                "  {name} mean {:.3} kN ({:+.4} % of static {:.3} kN), p-p {:.3} kN, RMS dyn {:.3} kN, dominant {:.1} Hz ({:.3} kN); wheel z mean {:.4} mm, p-p {:.4} mm",
                cf.stats.mean * 1e-3,
                cf.mean_relative_to_static * 100.0,
                w.static_load * 1e-3,
                cf.stats.peak_to_peak * 1e-3,
                cf.stats.rms_dynamic * 1e-3,
                cf.dominant_frequency,
                cf.dominant_amplitude * 1e-3,
                w.wheel_displacement.mean * 1e3,
                w.wheel_displacement.peak_to_peak * 1e3
            );
        }
    }
    if sim.end == RunEnd::Interrupted {
        eprintln!(
            "railvib: interrupted after {} of {} steps; outputs in {} are marked incomplete; {}",
            s.run.steps,
            s.run.steps_planned,
            dir.display(),
            railvib::run::window_note(&s.run)
        );
        return 130;
    }
    0
}

// ---------------------------------------------------------------------------------------------
// The commands
// ---------------------------------------------------------------------------------------------

/// `railvib run`: the whole case, in this process (in-process transport) or as track and
/// vehicle child processes coupled over iceoryx2.
fn cmd_run(args: RunArgs) -> Result<i32> {
    let RunArgs {
        case,
        out,
        force,
        quiet,
        vehicle,
        run_id,
        no_ros,
    } = args;
    let cfg = without_ros(case.load()?, no_ros);
    TrackNode::check_model(&cfg)?;
    let dir = out.unwrap_or_else(|| default_run_dir(&cfg));
    // Before any process starts: a bad or unwritable folder fails here, once.
    prepare_out_folder(&dir, force)?;
    let interrupt = interrupt_flag()?;
    if cfg.coupling.transport == TransportKind::InProcess && vehicle == VehicleSource::Internal {
        let sim = execute(&cfg, &dir, &progress_bar(quiet, "steps"), &interrupt)
            .with_context(|| format!("case `{}` did not run", cfg.name))?;
        return Ok(report(&cfg, &dir, &sim, quiet));
    }
    let run_id = run_id.unwrap_or_else(|| launch::unique_run_id(&cfg.name));
    railvib::coupling::ipc::check_run_id(&run_id)?;
    launch::run_processes(&launch::Launch {
        cfg: &cfg,
        dir: &dir,
        run_id: &run_id,
        external_vehicle: vehicle == VehicleSource::External,
        quiet,
        interrupt: &interrupt,
    })
}

/// `railvib track`: the track node, waiting for a vehicle on the run's services, then
/// stepping and writing the run folder.
fn cmd_track(args: TrackArgs) -> Result<i32> {
    let TrackArgs {
        node,
        out,
        force,
        quiet,
    } = args;
    let cfg = node.load()?;
    TrackNode::check_model(&cfg)?;
    let run_id = node.run_id(&cfg);
    let dir = out.unwrap_or_else(|| default_run_dir(&cfg));
    let interrupt = interrupt_flag()?;
    let launched = adopt_launcher("track")?;
    // Started by `railvib run`, the launcher prepared the folder.
    let made_here = !launched && !dir.exists();
    if !launched {
        prepare_out_folder(&dir, force)?;
    }
    let opts = IpcOptions::from_config(&cfg.coupling, &run_id);
    let announce = || {
        // Under `railvib run` the vehicle is its sibling (an external one is announced by
        // the launcher): nothing to wait for in the user's eyes.
        if !quiet && !launched {
            eprintln!(
                "railvib track: waiting up to {} s for a vehicle on {}… (protocol v{PROTOCOL_VERSION})",
                cfg.coupling.connect_timeout,
                service_name(&run_id, "")
            );
        }
    };
    let sim = match railvib::run::processes::execute_track(
        &cfg,
        &opts,
        &dir,
        &progress_bar(quiet, "steps"),
        Arc::clone(&interrupt),
        &announce,
    ) {
        Err(e) if interrupted_before_start(&e) => {
            eprintln!("railvib track: interrupted before a vehicle connected ({e})");
            if made_here {
                // Nothing ran: leave no empty folder behind (remove_dir keeps a non-empty one).
                let _ = std::fs::remove_dir(&dir);
            }
            return Ok(130);
        }
        r => r.with_context(|| format!("case `{}` did not run", cfg.name))?,
    };
    Ok(report(&cfg, &dir, &sim, quiet))
}

/// `railvib vehicle`: the vehicle node, stepping against a track on the run's services.
fn cmd_vehicle(args: VehicleArgs) -> Result<i32> {
    let VehicleArgs { node, out, quiet } = args;
    let cfg = node.load()?;
    let run_id = node.run_id(&cfg);
    let interrupt = interrupt_flag()?;
    let track_pid = if adopt_launcher("vehicle")? {
        railvib::platform::pid_from_env(railvib::platform::TRACK_PID_ENV)
    } else {
        None
    };
    let opts = IpcOptions::from_config(&cfg.coupling, &run_id);
    let end = match railvib::run::processes::execute_vehicle(
        &cfg,
        &opts,
        out.as_deref(),
        Arc::clone(&interrupt),
        track_pid,
    ) {
        Err(e) if interrupted_before_start(&e) => {
            eprintln!("railvib vehicle: interrupted before the track answered ({e})");
            return Ok(130);
        }
        r => r.with_context(|| format!("vehicle of case `{}` stopped", cfg.name))?,
    };
    if end.end == RunEnd::Interrupted {
        eprintln!(
            "railvib vehicle: interrupted after {} of {} steps",
            end.steps, end.steps_planned
        );
        return Ok(130);
    }
    if !quiet {
        eprintln!("railvib vehicle: {} steps in {:.2} s", end.steps, end.wall);
    }
    Ok(0)
}

/// `railvib receptance`: the frequency sweep of the track, its outputs and a summary.
fn cmd_receptance(args: ReceptanceArgs) -> Result<i32> {
    let ReceptanceArgs { case, out, quiet } = args;
    let cfg = case.load()?;
    let dir = out.unwrap_or_else(|| tagged_run_dir(&cfg, "receptance"));
    let interrupt = interrupt_flag()?;
    let bar = progress_bar(
        quiet || cfg.track.model == TrackModelKind::Beam,
        "frequencies",
    );
    let sweep = match railvib::run::receptance::sweep_with(&cfg, &bar, &interrupt) {
        Err(e @ RunError::SweepInterrupted { .. }) => {
            eprintln!("railvib: {e}");
            return Ok(130);
        }
        r => r?,
    };
    let summary = railvib::run::receptance::write(&cfg, &sweep, &dir)
        .with_context(|| format!("cannot write the receptance outputs to {}", dir.display()))?;
    if !quiet {
        println!(
            "railvib: receptance → {} ({} frequencies × {} cases in {:.2} s, load at x = {:.3} m)",
            dir.display(),
            summary.frequencies,
            summary.cases.len(),
            summary.wall_time,
            summary.load_x
        );
        for c in &summary.cases {
            let peaks: Vec<String> = c
                .magnitude_peaks
                .iter()
                .map(|p| format!("{:.0} Hz", p.frequency))
                .collect();
            println!("  {:<10} |a| peaks at {}", c.case, peaks.join(", "));
        }
    }
    Ok(0)
}

/// `railvib mesh`: the plane model's mesh, its pictures and a summary.
fn cmd_mesh(args: MeshArgs) -> Result<i32> {
    let MeshArgs { case, out, quiet } = args;
    let cfg = case.load()?;
    let dir = out.unwrap_or_else(|| tagged_run_dir(&cfg, "mesh"));
    let s = railvib::run::mesh::write(&cfg, &dir)
        .with_context(|| format!("cannot write the mesh to {}", dir.display()))?;
    if !quiet {
        println!(
            "railvib: mesh → {} (generated in {:.2} s, assembled in {:.2} s)",
            dir.display(),
            s.generation_time,
            s.assembly_time
        );
        println!(
            "  track {} elements, {} nodes, {} free DOFs; wheel {} elements, {} nodes, {:.2} kg with the axle",
            s.track_elements, s.track_nodes, s.track_free_dofs, s.wheel_elements, s.wheel_nodes, s.wheel_and_axle_mass
        );
        println!(
            "  contact elements {:.4} mm (rail), {:.4} mm (wheel); pad {:.3} mm → {:.1} MN/m",
            s.rail_contact_element_size * 1e3,
            s.wheel_contact_element_size * 1e3,
            s.pad_height * 1e3,
            s.pad_stiffness * 1e-6
        );
        for p in &s.parts {
            println!(
                "  {:<18} {:>6} elements {:>6} nodes {:>9.2} kg  aspect ≤ {:.2}, angles {:.1}–{:.1}°, Jacobian ratio ≥ {:.3}",
                p.part, p.elements, p.nodes, p.mass, p.max_aspect_ratio, p.min_angle, p.max_angle, p.min_jacobian_ratio
            );
        }
    }
    Ok(0)
}

/// `railvib contact`: the static contact study of the plane model and a summary.
/// `railvib energy`: the energy audit of the coupling.
fn cmd_energy(args: EnergyArgs) -> Result<i32> {
    let EnergyArgs {
        case,
        throw,
        samples,
        out,
        quiet,
    } = args;
    if !(throw.is_finite() && throw != 0.0 && (-10.0..=10.0).contains(&throw)) {
        return Err(
            railvib::config::ConfigError::range("--throw", throw, "[-10, 10] m/s, not 0").into(),
        );
    }
    if !(1..=1_000_000).contains(&samples) {
        return Err(
            railvib::config::ConfigError::range("--samples", samples, "1 ..= 1000000").into(),
        );
    }
    let cfg = case.load()?;
    TrackNode::check_model(&cfg)?;
    let interrupt = interrupt_flag()?;
    let a = railvib::run::energy::audit(
        &cfg,
        throw,
        samples,
        &progress_bar(quiet, "steps"),
        &interrupt,
    )
    .with_context(|| format!("energy audit of `{}`", cfg.name))?;
    if let Some(path) = &out {
        let text = serde_json::to_string_pretty(&a)?;
        std::fs::write(path, text).with_context(|| format!("write {}", path.display()))?;
    }
    let mut brief = serde_json::to_value(&a)?;
    if let Some(o) = brief.as_object_mut() {
        o.remove("samples");
    }
    println!("{}", serde_json::to_string_pretty(&brief)?);
    Ok(if a.status == "interrupted" { 130 } else { 0 })
}

fn cmd_contact(args: ContactArgs) -> Result<i32> {
    let ContactArgs {
        case,
        friction,
        out,
        quiet,
    } = args;
    if !(0.0..=1.0).contains(&friction) {
        usage!("--friction {friction} is out of range: use a value in [0, 1]");
    }
    let cfg = case.load()?;
    let dir = out.unwrap_or_else(|| tagged_run_dir(&cfg, "contact"));
    let s = railvib::run::contact::write_study(&cfg, friction, &dir)
        .with_context(|| format!("static contact into {}", dir.display()))?;
    if !quiet {
        println!(
            "railvib: static contact → {} ({} solves in {:.1} s)",
            dir.display(),
            s.solves.len(),
            s.wall_time
        );
        for c in &s.solves {
            println!(
                "  {:.4} mm, μ = {}: {} nodes in contact ({} sticking), half-width {:.3} mm (Hertz {:.3}), peak {:.1} MPa (Hertz {:.1}), approach {:.4} mm",
                c.element_size * 1e3,
                c.friction_coefficient,
                c.contact_nodes,
                c.stick_nodes,
                c.half_width * 1e3,
                c.hertz_half_width * 1e3,
                c.peak_pressure * 1e-6,
                c.hertz_peak_pressure * 1e-6,
                c.approach * 1e3
            );
        }
    }
    Ok(0)
}

/// `railvib config`: prints the resolved config, its time step and the track's size.
fn cmd_config(case: CaseArgs) -> Result<i32> {
    let cfg = case.load()?;
    let prepared = match railvib::run::Prepared::new(&cfg) {
        Ok(p) => p,
        // A valid config that the time-domain set-up refuses (a plane mesh whose fine part
        // does not cover a wheel path: a case for `mesh`, `contact` and `receptance`) is
        // still a config: print it and say what `run` would answer.
        Err(RunError::Config(e)) if cfg.track.model == TrackModelKind::Plane => {
            print!("{}", cfg.to_toml());
            println!("# run: refused: {e}");
            println!(
                "# this config is for `railvib mesh`, `contact` and `receptance` (plane track, \
                 frequency domain and statics)"
            );
            return Ok(0);
        }
        Err(e) => return Err(e.into()),
    };
    print!("{}", cfg.to_toml());
    println!(
        "# time step {:.6e} s, stable limit {:.6e} s, {} steps",
        prepared.dt(),
        prepared.dt_limit(),
        prepared.n_steps()
    );
    let t = prepared.track();
    println!(
        "# coupling: `{}` interface, communication step {:.6e} s ({} solver steps per exchange, {} exchanges)",
        t.interface_kind().name(),
        t.communication_step(),
        t.substeps(),
        t.n_exchanges()
    );
    let f = prepared.track().figures();
    println!(
        "# track: {} elements, {} DOFs, {} threads, set-up {:.2} s",
        f.elements,
        f.dofs,
        f.threads,
        prepared.setup_time()
    );
    if cfg.coupling.transport == TransportKind::Processes {
        let plane = cfg.track.model == TrackModelKind::Plane;
        let plan = cfg.coupling.core_plan(plane)?;
        let threads = cfg
            .coupling
            .resolved_track_threads(cfg.integration.threads, plane, plan);
        println!(
            "# two processes ({} wait): {plan}, {threads} track threads",
            format!("{:?}", cfg.coupling.wait).to_lowercase()
        );
    }
    Ok(0)
}

/// `railvib compare`: reads the run folders, writes the comparison and prints its table.
fn cmd_compare(args: CompareArgs) -> Result<i32> {
    let CompareArgs {
        runs,
        labels,
        out,
        max_frequency,
        window,
        quiet,
    } = args;
    let window = compare_window(window.as_deref())?;
    if !labels.is_empty() && labels.len() != runs.len() {
        usage!(
            "--labels has {} labels for {} runs: give one per run, comma-separated",
            labels.len(),
            runs.len()
        );
    }
    if !(max_frequency.is_finite() && max_frequency > 0.0) {
        usage!("--max-frequency = {max_frequency}: allowed (0, ∞) Hz");
    }
    let mut data = Vec::with_capacity(runs.len());
    for (i, dir) in runs.iter().enumerate() {
        let d = RunData::read(dir, labels.get(i).map(String::as_str).unwrap_or(""))?;
        data.push(d);
    }
    label_by_case(&mut data);
    let dir = out.unwrap_or_else(|| railvib::run::default_dir("compare"));
    let cmp = railvib::output::compare::write_comparison(&data, &dir, max_frequency, window)?;
    if !quiet {
        print!("{}", railvib::output::compare::markdown(&cmp.runs));
        println!("wrote {}", dir.display());
    }
    Ok(0)
}

/// The `--window START,END` of `railvib compare`, checked: finite, 0 ≤ START < END.
fn compare_window(window: Option<&[f64]>) -> Result<Option<[f64; 2]>> {
    Ok(match window {
        None => None,
        Some(&[a, b]) if a.is_finite() && b.is_finite() && 0.0 <= a && a < b => Some([a, b]),
        Some(w) => usage!(
            "--window = {}: give START,END in seconds with 0 ≤ START < END",
            w.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(",")
        ),
    })
}

/// Default labels of runs without one: the case names, numbered where two runs share one.
fn label_by_case(data: &mut [RunData]) {
    for i in 0..data.len() {
        if data[i].label.is_empty() {
            let case = data[i].summary["case"]
                .as_str()
                .unwrap_or("run")
                .to_string();
            let same = data
                .iter()
                .filter(|d| d.summary["case"].as_str() == Some(case.as_str()))
                .count();
            data[i].label = if same > 1 {
                format!("{case} #{}", i + 1)
            } else {
                case
            };
        }
    }
}

/// `railvib inspect`: describes an MCAP log.
fn cmd_inspect(args: InspectArgs) -> Result<i32> {
    let InspectArgs { file } = args;
    // A file that is not an MCAP log is a wrong argument (exit 2), not a failure of the reader.
    let mut magic = [0u8; 8];
    let head = std::fs::File::open(&file)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok();
    if !head || !magic.starts_with(mcap::MAGIC) {
        usage!(
            "cannot inspect {}: not an MCAP file (missing, shorter than 8 bytes or without the \
             MCAP magic bytes); give a telemetry.mcap or rail_view.mcap",
            file.display()
        );
    }
    let info = railvib::telemetry::inspect::inspect(&file)
        .with_context(|| format!("cannot inspect {}", file.display()))?;
    print!("{info}");
    Ok(0)
}

/// `railvib fmu`: writes the case's track as `railvib_track.fmu` (the case is validated and
/// checked as `railvib track` would, so a bad config is refused here, not in a master).
fn cmd_fmu(args: FmuArgs) -> Result<i32> {
    use railvib::fmi::{FmiVersion, LIBRARY_FILE};
    let FmuArgs {
        case,
        out,
        fmi,
        quiet,
    } = args;
    let cfg = case.load()?;
    TrackNode::check_model(&cfg)?;
    let exe = std::env::current_exe().context("cannot find the railvib binary to pack")?;
    let library = match std::env::var_os("RAILVIB_FMU_LIBRARY") {
        Some(p) => PathBuf::from(p),
        None => exe
            .parent()
            .map(|d| d.join(LIBRARY_FILE))
            .unwrap_or_else(|| PathBuf::from(LIBRARY_FILE)),
    };
    if !library.is_file() {
        eprintln!(
            "railvib fmu: error: the FMU library {} is missing; build it with `cargo build --release --workspace` (or point RAILVIB_FMU_LIBRARY at it)",
            library.display()
        );
        return Ok(1);
    }
    let version = match fmi {
        FmiArg::Two => FmiVersion::V2,
        FmiArg::Three => FmiVersion::V3,
    };
    let t0 = std::time::Instant::now();
    // A failure to write is a runtime failure (exit 1), not a usage error.
    let path = match railvib::fmi::package::write_fmu(&cfg, version, &out, &library, &exe) {
        Ok(p) => p,
        Err(e) => {
            eprintln!(
                "railvib fmu: error: cannot write the FMU into {}: {e}",
                out.display()
            );
            return Ok(1);
        }
    };
    if !quiet {
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        eprintln!(
            "railvib fmu: wrote {} (FMI {}, {} wheels, `{}` interface, communication step {} s, {:.1} MB) in {:.2} s",
            path.display(),
            version.text(),
            railvib::vehicle::build(&cfg).n_wheels(),
            railvib::coupling::messages::InterfaceKind::from(cfg.coupling.interface).name(),
            cfg.coupling.communication_step,
            size as f64 / 1e6,
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(0)
}

/// `railvib cantilever`: the transition-scheme check of the study's Table 4.
fn cmd_cantilever(args: CantileverArgs) -> Result<i32> {
    let CantileverArgs { out, quiet } = args;
    let dir = out.unwrap_or_else(|| railvib::run::default_dir("cantilever"));
    let cfg = RunConfig::default_case(&[])?;
    let s = railvib::run::cantilever::write(&cfg, &dir)
        .with_context(|| format!("cannot write the cantilever study to {}", dir.display()))?;
    if !quiet {
        println!(
            "railvib: cantilever → {} (exact end deflection {}; {:.2} s)",
            dir.display(),
            s.exact,
            s.wall_time
        );
        println!("  family  scheme   refine  elements (tri)  nodes  corner     error %   mean       error %");
        for (fam, rows) in [("study", &s.study_family), ("rail", &s.rail_family)] {
            for r in rows {
                println!(
                    "  {fam:<6}  {:<7}  {:>6}  {:>8} ({:>3})  {:>5}  {:>9.3}  {:>7.2}  {:>9.3}  {:>7.2}",
                    r.scheme,
                    r.refine,
                    r.elements,
                    r.triangles,
                    r.nodes,
                    r.tip.corner,
                    100.0 * r.corner_error,
                    r.tip.mean,
                    100.0 * r.mean_error
                );
            }
        }
    }
    Ok(0)
}

/// Progress of `railvib study`: one line per part and a bar of its steps or frequencies.
struct StudyLines {
    quiet: bool,
    bar: Mutex<Bar>,
}

impl railvib::run::Progress for StudyLines {
    fn start(&self, total: u64) {
        self.bar
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .start(total);
    }
    fn update(&self, done: u64) {
        self.bar
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .update(done);
    }
    fn finish(&self) {
        self.bar.lock().unwrap_or_else(|e| e.into_inner()).finish();
    }
}

impl railvib::study::StudyObserver for StudyLines {
    fn planned(&self, to_run: usize, reused: usize, estimate: f64) {
        if !self.quiet {
            eprintln!(
                "railvib study: {to_run} parts to run, {reused} reused or not planned; estimated {}",
                railvib::study::human_time(estimate)
            );
        }
    }
    fn part_start(
        &self,
        index: usize,
        count: usize,
        part: &railvib::study::Part,
        size: &str,
        estimate: f64,
    ) {
        if self.quiet {
            return;
        }
        eprintln!(
            "[{index}/{count}] {} ({}; {}) — estimated {}",
            part.id,
            part.feeds,
            size,
            railvib::study::human_time(estimate)
        );
        let unit = match part.kind {
            railvib::study::PartKind::Run => "steps",
            railvib::study::PartKind::Receptance => "frequencies",
            _ => "",
        };
        *self.bar.lock().unwrap_or_else(|e| e.into_inner()) = progress_bar(false, unit);
    }
    fn progress(&self) -> &(dyn railvib::run::Progress + Sync) {
        self
    }
    fn rejected(&self, part: &railvib::study::Part, folder: &std::path::Path, why: &str) {
        if !self.quiet {
            eprintln!(
                "railvib study: not reusing {} for part {}: {why}",
                folder.display(),
                part.id
            );
        }
    }
    fn part_end(
        &self,
        part: &railvib::study::Part,
        state: &railvib::study::PartState,
        remaining: f64,
    ) {
        self.bar.lock().unwrap_or_else(|e| e.into_inner()).finish();
        if self.quiet {
            return;
        }
        use railvib::study::PartState;
        let what = match state {
            PartState::Ran { wall_time, .. } => {
                format!("done in {}", railvib::study::human_time(*wall_time))
            }
            PartState::Reused { .. } => "reused".to_string(),
            PartState::Missing { reason } => reason.clone(),
        };
        eprintln!(
            "      {}: {what}; about {} left",
            part.id,
            railvib::study::human_time(remaining)
        );
    }
}

/// `railvib study`: runs or reuses every part, then writes the report.
fn cmd_study(args: StudyArgs) -> Result<i32> {
    let StudyArgs {
        out,
        plane,
        runs,
        resume,
        quick,
        quiet,
    } = args;
    let study = railvib::study::Study::new(railvib::study::StudyOptions {
        out: out.clone(),
        plane,
        runs,
        resume,
        quick,
    })?;
    let interrupt = interrupt_flag()?;
    let lines = StudyLines {
        quiet,
        bar: Mutex::new(Bar::Terminal(ProgressBar::hidden())),
    };
    let (record, interrupted) = match study.run(&lines, &interrupt) {
        Ok(r) => r,
        Err(e @ railvib::study::StudyError::Folder { .. }) => return Err(e.into()),
        Err(e) => {
            eprintln!("railvib study: error: {e}");
            return Ok(1);
        }
    };
    let missing: Vec<&str> = record
        .parts
        .iter()
        .filter(|r| r.folder().is_none())
        .map(|r| r.id.as_str())
        .collect();
    if !quiet {
        eprintln!(
            "railvib study: report → {} ({} of {} parts{})",
            out.join("report.html").display(),
            record.parts.len() - missing.len(),
            record.parts.len(),
            if missing.is_empty() {
                String::new()
            } else {
                format!("; missing: {}", missing.join(", "))
            }
        );
    }
    if interrupted {
        return Ok(130);
    }
    let failed = record.parts.iter().any(|r| {
        matches!(&r.state, railvib::study::PartState::Missing { reason } if reason.starts_with("failed"))
    });
    Ok(if failed { 1 } else { 0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use railvib::error::StaticSolveError;

    #[test]
    fn an_indefinite_stiffness_or_an_unreachable_pad_is_a_config_error_and_a_failed_assembly_a_runtime_one(
    ) {
        let through_layers = |e: StaticSolveError| {
            anyhow::Error::from(RunError::from(e)).context("case `x` did not run")
        };
        let indefinite = through_layers(StaticSolveError::Factorisation("pivot 3".into()));
        assert_eq!(exit_code(&indefinite), 2);
        let vehicle = through_layers(StaticSolveError::Vehicle("singular".into()));
        assert_eq!(exit_code(&vehicle), 2);
        let assembly = through_layers(StaticSolveError::Assembly("out of memory".into()));
        assert_eq!(exit_code(&assembly), 1);
        let pad = anyhow::Error::from(RunError::from(
            railvib::track::plane::track::PlaneError::PadStiffness {
                target: 2e8,
                hi: 1.0,
                lo: 0.5,
            },
        ));
        assert_eq!(exit_code(&pad), 2);
        let folder = anyhow::Error::from(OutputError::NotAFolder { path: "x".into() });
        assert_eq!(exit_code(&folder), 2);
    }
}
