//! `railvib` command line: thin wrapper over the library.

mod launch;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use railvib::config::{RunConfig, TransportKind};
use railvib::coupling::in_process::RunEnd;
use railvib::coupling::ipc::{service_name, IpcOptions};
use railvib::coupling::messages::PROTOCOL_VERSION;
use railvib::run::{default_run_dir, execute, Progress, Simulated};

/// Rail-wheel vibration co-simulator.
#[derive(Parser)]
#[command(name = "railvib", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The case a command works on: a config file (or the embedded default) and overrides.
#[derive(clap::Args)]
struct CaseArgs {
    /// Case config (TOML). Without it the embedded default case,
    /// launch_configs/beam_single_21.toml.
    config: Option<PathBuf>,
    /// Override a config field, e.g. --set motion.speed=42 (repeatable; dotted path, TOML
    /// value).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl CaseArgs {
    fn load(&self) -> Result<RunConfig> {
        Ok(match &self.config {
            Some(p) => RunConfig::from_file_with_overrides(p, &self.overrides)?,
            None => RunConfig::default_case(&self.overrides)?,
        })
    }
}

/// The case of a node process: `--config FILE` (or `-` for stdin) and overrides.
#[derive(clap::Args)]
struct NodeArgs {
    /// Case config (TOML file, or `-` to read it from stdin). Without it the embedded default
    /// case.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override a config field, e.g. --set motion.speed=42 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Run id: the iceoryx2 services are railvib/<RUN_ID>/…; track and vehicle must use the
    /// same one. Default: the case name.
    #[arg(long)]
    run_id: Option<String>,
    /// Do not publish to ROS 2 (telemetry.ros.enabled = false); the MCAP log is still written.
    #[arg(long)]
    no_ros: bool,
}

impl NodeArgs {
    fn load(&self) -> Result<RunConfig> {
        Ok(match &self.config {
            Some(p) if p.as_os_str() == "-" => {
                let mut text = String::new();
                std::io::stdin()
                    .read_to_string(&mut text)
                    .context("cannot read the config from stdin")?;
                RunConfig::from_toml_with_overrides(&text, "<stdin>", &self.overrides)?
            }
            Some(p) => RunConfig::from_file_with_overrides(p, &self.overrides)?,
            None => RunConfig::default_case(&self.overrides)?,
        })
        .map(|c| without_ros(c, self.no_ros))
    }

    fn run_id(&self, cfg: &RunConfig) -> String {
        self.run_id.clone().unwrap_or_else(|| cfg.name.clone())
    }
}

/// The default folder of a non-run command: runs/<name>-<tag>-<UTC time>.
fn tagged_run_dir(cfg: &RunConfig, tag: &str) -> PathBuf {
    let mut c = cfg.clone();
    c.name = format!("{}-{tag}", cfg.name);
    default_run_dir(&c)
}

/// `cfg` with ROS 2 publishing switched off when `no_ros` is set.
fn without_ros(mut cfg: RunConfig, no_ros: bool) -> RunConfig {
    if no_ros {
        cfg.telemetry.ros.enabled = false;
    }
    cfg
}

/// Who drives the vehicle side of `railvib run`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum VehicleSource {
    /// railvib's own vehicle process.
    Internal,
    /// Start only the track and wait for an outside vehicle speaking the step protocol.
    External,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case: start the track and vehicle processes, couple them over iceoryx2, and
    /// write the run folder.
    Run {
        #[command(flatten)]
        case: CaseArgs,
        /// Run folder (default runs/<name>-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar or summary.
        #[arg(long)]
        quiet: bool,
        /// `internal` (default): railvib's own vehicle process; `external`: start only the
        /// track and wait (coupling.connect_timeout) for an outside vehicle on the run's
        /// services.
        #[arg(long, value_enum, default_value = "internal")]
        vehicle: VehicleSource,
        /// Run id of the iceoryx2 services railvib/<RUN_ID>/… (default: unique per run).
        #[arg(long)]
        run_id: Option<String>,
        /// Do not publish to ROS 2 (telemetry.ros.enabled = false); the MCAP log is still
        /// written.
        #[arg(long)]
        no_ros: bool,
    },
    /// The track node alone (server side of the lockstep): waits for a vehicle, steps, and
    /// writes the run folder.
    Track {
        #[command(flatten)]
        node: NodeArgs,
        /// Run folder (default runs/<name>-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar or summary.
        #[arg(long)]
        quiet: bool,
    },
    /// The vehicle node alone (client side of the lockstep).
    Vehicle {
        #[command(flatten)]
        node: NodeArgs,
        /// Folder to write vehicle.csv into (normally the track's run folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No messages on success.
        #[arg(long)]
        quiet: bool,
    },
    /// Frequency-domain response of the beam track to a harmonic point force (receptance,
    /// mobility, accelerance; track alone, with the wheel mass, with the wheel on the Hertz
    /// spring), deflection shapes and plots.
    Receptance {
        #[command(flatten)]
        case: CaseArgs,
        /// Output folder (default runs/<name>-receptance-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary on stdout.
        #[arg(long)]
        quiet: bool,
    },
    /// Generate the plane model's mesh (track and wheel, `[track.plane]`): `mesh.vtu` for
    /// ParaView, `mesh.json` with counts, element quality and masses, and PNG pictures of the
    /// whole model, the contact zone, the graded rail and a tie between rail parts.
    Mesh {
        #[command(flatten)]
        case: CaseArgs,
        /// Output folder (default runs/<name>-mesh-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary on stdout.
        #[arg(long)]
        quiet: bool,
    },
    /// Static wheel-on-rail contact of the plane model under the dead load at 1.75, 0.875 and
    /// 0.4375 mm contact elements, frictionless and with friction, against 2D Hertz line
    /// contact: `contact_pressure.csv`, `contact_pressure.png`, `contact.json`.
    Contact {
        #[command(flatten)]
        case: CaseArgs,
        /// Coulomb friction coefficient of the frictional solves, in [0, 1] (0: frictionless
        /// only).
        #[arg(long, default_value_t = 0.3)]
        friction: f64,
        /// Output folder (default runs/<name>-contact-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary on stdout.
        #[arg(long)]
        quiet: bool,
    },
    /// Print the resolved config (defaults filled in, overrides applied) and its stable step.
    Config {
        #[command(flatten)]
        case: CaseArgs,
    },
    /// Compare run folders side by side (e.g. the beam and the plane run of one study case):
    /// writes `comparison.md` (also printed), `comparison.json`, and the contact force, its
    /// spectrum and the wheel displacement of every run on common plots.
    Compare {
        /// Run folders, two or more (e.g. runs/beam_single_21-… runs/plane_single_21-…).
        #[arg(required = true, num_args = 2..)]
        runs: Vec<PathBuf>,
        /// Labels for tables and legends, one per run, comma-separated (default: each run's
        /// case name).
        #[arg(long, value_delimiter = ',')]
        labels: Vec<String>,
        /// Output folder (default runs/compare-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Highest frequency of the spectrum plot [Hz], > 0.
        #[arg(long, default_value_t = 2000.0)]
        max_frequency: f64,
        /// Window START,END [s], 0 ≤ START < END, inside every run: every figure, plot and
        /// spectrum is then computed from the runs' timeseries.csv over it (default: each
        /// run's own analysis window, figures from its summary.json).
        #[arg(
            long,
            value_delimiter = ',',
            value_name = "START,END",
            allow_negative_numbers = true
        )]
        window: Option<Vec<f64>>,
        /// No table on stdout.
        #[arg(long)]
        quiet: bool,
    },
    /// Describe an MCAP log: channels, message counts, time range, the stored config.
    Inspect {
        /// The MCAP file, e.g. runs/<run>/telemetry.mcap.
        file: PathBuf,
    },
}

struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn update(&self, done: u64) {
        self.0.set_position(done);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

fn main() {
    let cli = Cli::parse();
    let who = match cli.command {
        Command::Track { .. } => "railvib track",
        Command::Vehicle { .. } => "railvib vehicle",
        _ => "railvib",
    };
    match real_main(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            // `{:#}` prints the whole cause chain on one line, without a backtrace.
            eprintln!("{who}: error: {e:#}");
            std::process::exit(2);
        }
    }
}

/// True for an interruption (SIGINT/SIGTERM) during the handshake: nothing ran, exit 130.
fn interrupted_before_start(e: &railvib::error::RunError) -> bool {
    matches!(
        e,
        railvib::error::RunError::Coupling(railvib::error::CouplingError::Interrupted { .. })
    )
}

/// A flag raised by SIGINT, SIGTERM or SIGHUP.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupt);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;
    Ok(interrupt)
}

fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(0);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({eta} left)",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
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
            "railvib: interrupted after {} of {} steps; outputs in {} are marked incomplete",
            s.run.steps,
            s.run.steps_planned,
            dir.display()
        );
        return 130;
    }
    0
}

/// Runs the command; returns the exit status.
fn real_main(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Run {
            case,
            out,
            quiet,
            vehicle,
            run_id,
            no_ros,
        } => {
            let cfg = without_ros(case.load()?, no_ros);
            railvib::coupling::track_node::TrackNode::check_model(&cfg)?;
            let dir = out.unwrap_or_else(|| default_run_dir(&cfg));
            let interrupt = interrupt_flag()?;
            if cfg.coupling.transport == TransportKind::InProcess
                && vehicle == VehicleSource::Internal
            {
                let sim = execute(&cfg, &dir, &Bar(progress_bar(quiet)), &interrupt)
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
        Command::Track { node, out, quiet } => {
            let cfg = node.load()?;
            railvib::coupling::track_node::TrackNode::check_model(&cfg)?;
            let run_id = node.run_id(&cfg);
            let dir = out.unwrap_or_else(|| default_run_dir(&cfg));
            let interrupt = interrupt_flag()?;
            let opts = IpcOptions::from_config(&cfg.coupling, &run_id);
            let announce = || {
                if !quiet {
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
                &Bar(progress_bar(quiet)),
                Arc::clone(&interrupt),
                &announce,
            ) {
                Err(e) if interrupted_before_start(&e) => {
                    eprintln!("railvib track: interrupted before a vehicle connected ({e})");
                    return Ok(130);
                }
                r => r.with_context(|| format!("case `{}` did not run", cfg.name))?,
            };
            Ok(report(&cfg, &dir, &sim, quiet))
        }
        Command::Vehicle { node, out, quiet } => {
            let cfg = node.load()?;
            let run_id = node.run_id(&cfg);
            let interrupt = interrupt_flag()?;
            let opts = IpcOptions::from_config(&cfg.coupling, &run_id);
            let end = match railvib::run::processes::execute_vehicle(
                &cfg,
                &opts,
                out.as_deref(),
                Arc::clone(&interrupt),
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
        Command::Contact {
            case,
            friction,
            out,
            quiet,
        } => {
            if !(0.0..=1.0).contains(&friction) {
                anyhow::bail!("--friction {friction} is out of range: use a value in [0, 1]");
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
        Command::Mesh { case, out, quiet } => {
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
        Command::Receptance { case, out, quiet } => {
            let cfg = case.load()?;
            let dir = out.unwrap_or_else(|| tagged_run_dir(&cfg, "receptance"));
            let interrupt = interrupt_flag()?;
            let bar =
                progress_bar(quiet || cfg.track.model == railvib::config::TrackModelKind::Beam);
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} frequencies ({eta} left)",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            let sweep = match railvib::run::receptance::sweep_with(&cfg, &Bar(bar), &interrupt) {
                Err(e @ railvib::error::RunError::SweepInterrupted { .. }) => {
                    eprintln!("railvib: {e}");
                    return Ok(130);
                }
                r => r?,
            };
            let summary =
                railvib::run::receptance::write(&cfg, &sweep, &dir).with_context(|| {
                    format!("cannot write the receptance outputs to {}", dir.display())
                })?;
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
        Command::Compare {
            runs,
            labels,
            out,
            max_frequency,
            window,
            quiet,
        } => {
            use railvib::output::compare::{write_comparison, RunData};
            let window = match window.as_deref() {
                None => None,
                Some(&[a, b]) if a.is_finite() && b.is_finite() && 0.0 <= a && a < b => {
                    Some([a, b])
                }
                Some(w) => anyhow::bail!(
                    "--window = {}: give START,END in seconds with 0 ≤ START < END",
                    w.iter()
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(",")
                ),
            };
            if !labels.is_empty() && labels.len() != runs.len() {
                anyhow::bail!(
                    "--labels has {} labels for {} runs: give one per run, comma-separated",
                    labels.len(),
                    runs.len()
                );
            }
            if !(max_frequency.is_finite() && max_frequency > 0.0) {
                anyhow::bail!("--max-frequency = {max_frequency}: allowed (0, ∞) Hz");
            }
            let mut data = Vec::with_capacity(runs.len());
            for (i, dir) in runs.iter().enumerate() {
                let d = RunData::read(dir, labels.get(i).map(String::as_str).unwrap_or(""))?;
                data.push(d);
            }
            // Default labels: the case names, numbered where two runs share one.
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
            let dir = out.unwrap_or_else(|| railvib::run::default_dir("compare"));
            let cmp = write_comparison(&data, &dir, max_frequency, window)?;
            if !quiet {
                print!("{}", railvib::output::compare::markdown(&cmp.runs));
                println!("wrote {}", dir.display());
            }
            Ok(0)
        }
        Command::Inspect { file } => {
            let info = railvib::telemetry::inspect::inspect(&file)
                .with_context(|| format!("cannot inspect {}", file.display()))?;
            print!("{info}");
            Ok(0)
        }
        Command::Config { case } => {
            let cfg = case.load()?;
            let prepared = railvib::run::Prepared::new(&cfg)?;
            print!("{}", cfg.to_toml());
            println!(
                "# time step {:.6e} s, stable limit {:.6e} s, {} steps",
                prepared.dt(),
                prepared.dt_limit(),
                prepared.n_steps()
            );
            let f = prepared.track().figures();
            println!(
                "# track: {} elements, {} DOFs, {} threads, set-up {:.2} s",
                f.elements,
                f.dofs,
                f.threads,
                prepared.setup_time()
            );
            if cfg.coupling.transport == railvib::config::TransportKind::Processes {
                let plane = cfg.track.model == railvib::config::TrackModelKind::Plane;
                let plan = cfg.coupling.core_plan(plane)?;
                let threads =
                    cfg.coupling
                        .resolved_track_threads(cfg.integration.threads, plane, plan);
                println!(
                    "# two processes ({} wait): {plan}, {threads} track threads",
                    format!("{:?}", cfg.coupling.wait).to_lowercase()
                );
            }
            Ok(0)
        }
    }
}
