//! The command line surface of `railvib`: the subcommands, their arguments (the clap help
//! comes from the doc comments here), and how the case arguments become a [`RunConfig`].

use std::io::Read;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use railvib::config::RunConfig;

/// Rail-wheel vibration co-simulator.
#[derive(Parser)]
#[command(name = "railvib", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The case a command works on: a config file (or the embedded default) and overrides.
#[derive(Args)]
pub struct CaseArgs {
    /// Case config (TOML). Without it (and without --case) the embedded default case,
    /// launch_configs/beam_single_21.toml.
    pub config: Option<PathBuf>,
    /// A launch config embedded in the binary, by name (`railvib cases` lists them), e.g.
    /// --case beam_bogie_21.
    #[arg(long, value_name = "NAME", conflicts_with = "config")]
    pub case: Option<String>,
    /// Override a config field, e.g. --set motion.speed=42 (repeatable; dotted path, TOML
    /// value).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl CaseArgs {
    /// The resolved case: the config file (or the embedded default) with the overrides.
    pub fn load(&self) -> Result<RunConfig> {
        Ok(match (&self.config, &self.case) {
            (Some(p), _) => RunConfig::from_file_with_overrides(p, &self.overrides)?,
            (None, Some(name)) => railvib::config::cases::load(name, &self.overrides)?,
            (None, None) => RunConfig::default_case(&self.overrides)?,
        })
    }
}

/// The case of a node process: `--config FILE` (or `-` for stdin) and overrides.
#[derive(Args)]
pub struct NodeArgs {
    /// Case config (TOML file, or `-` to read it from stdin). Without it the embedded default
    /// case.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a config field, e.g. --set motion.speed=42 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Run id: the iceoryx2 services are railvib/<RUN_ID>/…; track and vehicle must use the
    /// same one. Default: the case name.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Do not publish to ROS 2 (telemetry.ros.enabled = false); the MCAP log is still written.
    #[arg(long)]
    pub no_ros: bool,
}

impl NodeArgs {
    /// The resolved case: from the file, stdin (`-`) or the embedded default, with the
    /// overrides and `--no-ros` applied.
    pub fn load(&self) -> Result<RunConfig> {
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

    /// The run id of the services: `--run-id`, or else the case name.
    pub fn run_id(&self, cfg: &RunConfig) -> String {
        self.run_id.clone().unwrap_or_else(|| cfg.name.clone())
    }
}

/// `cfg` with ROS 2 publishing switched off when `no_ros` is set.
pub fn without_ros(mut cfg: RunConfig, no_ros: bool) -> RunConfig {
    if no_ros {
        cfg.telemetry.ros.enabled = false;
    }
    cfg
}

/// Who drives the vehicle side of `railvib run`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VehicleSource {
    /// railvib's own vehicle process.
    Internal,
    /// Start only the track and wait for an outside vehicle speaking the step protocol.
    External,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Run a case: start the track and vehicle processes, couple them over iceoryx2, and
    /// write the run folder.
    Run(RunArgs),
    /// The track node alone (server side of the lockstep): waits for a vehicle, steps, and
    /// writes the run folder.
    Track(TrackArgs),
    /// The vehicle node alone (client side of the lockstep).
    Vehicle(VehicleArgs),
    /// Frequency-domain response of the beam track to a harmonic point force (receptance,
    /// mobility, accelerance; track alone, with the wheel mass, with the wheel on the Hertz
    /// spring), deflection shapes and plots.
    Receptance(ReceptanceArgs),
    /// Generate the plane model's mesh (track and wheel, `[track.plane]`): `mesh.vtu` for
    /// ParaView, `mesh.json` with counts, element quality and masses, and PNG pictures of the
    /// whole model, the contact zone, the graded rail and a tie between rail parts.
    Mesh(MeshArgs),
    /// Static wheel-on-rail contact of the plane model under the dead load at 1.75, 0.875 and
    /// 0.4375 mm contact elements, frictionless and with friction, against 2D Hertz line
    /// contact: `contact_pressure.csv`, `contact_pressure.png`, `contact.json`.
    Contact(ContactArgs),
    /// Print the resolved config (defaults filled in, overrides applied) and its stable step.
    Config(CaseArgs),
    /// Energy audit of the coupling: throw the wheels down from the static equilibrium, run
    /// the case in one process and report how far the mechanical energy of track, contacts
    /// and vehicle strays from its start (run it undamped: a scheme that makes energy is
    /// unstable). Prints JSON.
    Energy(EnergyArgs),
    /// Compare run folders side by side (e.g. the beam and the plane run of one study case):
    /// writes `comparison.md` (also printed), `comparison.json`, and the contact force, its
    /// spectrum and the wheel displacement of every run on common plots.
    Compare(CompareArgs),
    /// Describe an MCAP log: channels, message counts, time range, the stored config.
    Inspect(InspectArgs),
    /// Write `railvib_track.fmu`: the track of the case as an FMI co-simulation FMU (3.0, or
    /// 2.0 with `--fmi 2`) for a vehicle-dynamics tool; inside a master it starts
    /// `railvib track` as its own process, one communication step per doStep.
    Fmu(FmuArgs),
    /// The Pian–Sumihara cantilever on meshes with one transition of each scheme (the
    /// study's Table 4 and Figs. 8, 10): `cantilever.json`, `cantilever.csv`, mesh pictures.
    Cantilever(CantileverArgs),
    /// The source study reproduced: runs or reuses every case its comparison needs and writes
    /// `report.html` and `report.md` with railvib's version of each figure and table beside
    /// the study's values (`docs/study_values.toml`). The plane time-domain cases (40–60 min
    /// each) run only with `--plane`.
    Study(StudyArgs),
    /// List the launch configs embedded in the binary (run one with `--case NAME`; print its
    /// TOML with `railvib cases NAME`).
    Cases(CasesArgs),
    /// Print a shell completion script, e.g. `railvib completions bash >
    /// ~/.local/share/bash-completion/completions/railvib`.
    Completions(CompletionsArgs),
    /// Write the man pages (railvib.1 and one per subcommand, railvib-run.1, …) into a folder.
    Man(ManArgs),
}

/// Arguments of `railvib cases`.
#[derive(Args)]
pub struct CasesArgs {
    /// Print this case's TOML instead of the list.
    pub name: Option<String>,
}

/// Arguments of `railvib completions`.
#[derive(Args)]
pub struct CompletionsArgs {
    /// The shell.
    pub shell: clap_complete::Shell,
}

/// Arguments of `railvib man`.
#[derive(Args)]
pub struct ManArgs {
    /// Folder for the pages (created if missing).
    #[arg(long, default_value = "man")]
    pub out: PathBuf,
}

/// FMI version of `railvib fmu`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FmiArg {
    /// FMI 2.0 co-simulation.
    #[value(name = "2")]
    Two,
    /// FMI 3.0 co-simulation (default).
    #[value(name = "3")]
    Three,
}

/// Arguments of `railvib fmu`.
#[derive(Args)]
pub struct FmuArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Folder to write railvib_track.fmu into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// FMI version of the FMU.
    #[arg(long, value_enum, default_value = "3")]
    pub fmi: FmiArg,
    /// No message on success.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib run`.
#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Run folder (default runs/<name>-<UTC time>). It must be new or empty, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Use a non-empty --out folder: first remove the files a run writes there (config.toml,
    /// INCOMPLETE, metadata.yaml and every top-level *.csv, *.png, *.svg, *.mcap, *.vtu,
    /// *.pvd, *.json); other entries stay.
    #[arg(long)]
    pub force: bool,
    /// No progress bar or summary.
    #[arg(long)]
    pub quiet: bool,
    /// `internal` (default): railvib's own vehicle process; `external`: start only the
    /// track and wait (coupling.connect_timeout) for an outside vehicle on the run's
    /// services.
    #[arg(long, value_enum, default_value = "internal")]
    pub vehicle: VehicleSource,
    /// Run id of the iceoryx2 services railvib/<RUN_ID>/… (default: unique per run).
    #[arg(long)]
    pub run_id: Option<String>,
    /// Do not publish to ROS 2 (telemetry.ros.enabled = false); the MCAP log is still
    /// written.
    #[arg(long)]
    pub no_ros: bool,
}

/// Arguments of `railvib track`.
#[derive(Args)]
pub struct TrackArgs {
    #[command(flatten)]
    pub node: NodeArgs,
    /// Run folder (default runs/<name>-<UTC time>). It must be new or empty, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Use a non-empty --out folder: first remove the files a run writes there (as
    /// `railvib run --force`); other entries stay.
    #[arg(long)]
    pub force: bool,
    /// No progress bar or summary.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib vehicle`.
#[derive(Args)]
pub struct VehicleArgs {
    #[command(flatten)]
    pub node: NodeArgs,
    /// Folder to write vehicle.csv into (normally the track's run folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No messages on success.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib receptance`.
#[derive(Args)]
pub struct ReceptanceArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Output folder (default runs/<name>-receptance-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No summary on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib mesh`.
#[derive(Args)]
pub struct MeshArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Output folder (default runs/<name>-mesh-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No summary on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib contact`.
/// `railvib energy`.
#[derive(Args)]
pub struct EnergyArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Vertical velocity the wheels are thrown with at t = 0 [m/s] (negative: down), in
    /// [-10, 10], not 0.
    #[arg(long, default_value_t = -0.1, allow_negative_numbers = true)]
    pub throw: f64,
    /// Energy samples over the run, 1 ..= 1e6.
    #[arg(long, default_value_t = 200)]
    pub samples: u64,
    /// Also write the samples, `[time [s], E − E₀ [J]]` pairs, with the figures to this JSON
    /// file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct ContactArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Coulomb friction coefficient of the frictional solves, in [0, 1] (0: frictionless
    /// only).
    #[arg(long, default_value_t = 0.3)]
    pub friction: f64,
    /// Output folder (default runs/<name>-contact-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No summary on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib cantilever`.
#[derive(Args)]
pub struct CantileverArgs {
    /// Output folder (default runs/cantilever-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No table on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib study`.
#[derive(Args)]
pub struct StudyArgs {
    /// The study's folder: `report.html`, `report.md`, `figures/`, `runs/<part>/`,
    /// `study.json`. Rerunning the same command resumes an interrupted study.
    #[arg(long)]
    pub out: PathBuf,
    /// Also run the plane time-domain cases (about 40–60 min each on two cores).
    #[arg(long)]
    pub plane: bool,
    /// Reuse run folders made earlier (by `railvib run`, `receptance`, … or another study)
    /// whose resolved config matches a part's; repeatable. A folder of the same case with
    /// another config is reported, not used.
    #[arg(long = "runs", value_name = "DIR")]
    pub runs: Vec<PathBuf>,
    /// Work in an `--out` that holds another study's runs or other files: parts whose config
    /// differs are run again.
    #[arg(long)]
    pub resume: bool,
    /// The quick study: short runs, coarse sweeps and meshes (minutes; not the study's cases).
    #[arg(long)]
    pub quick: bool,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// Run folders, two or more (e.g. runs/beam_single_21-… runs/plane_single_21-…).
    #[arg(required = true, num_args = 2..)]
    pub runs: Vec<PathBuf>,
    /// Labels for tables and legends, one per run, comma-separated (default: each run's
    /// case name).
    #[arg(long, value_delimiter = ',')]
    pub labels: Vec<String>,
    /// Output folder (default runs/compare-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Highest frequency of the spectrum plot [Hz], > 0.
    #[arg(long, default_value_t = 2000.0)]
    pub max_frequency: f64,
    /// Window START,END [s], 0 ≤ START < END, inside every run: every figure, plot and
    /// spectrum is then computed from the runs' timeseries.csv over it (default: each
    /// run's own analysis window, figures from its summary.json).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "START,END",
        allow_negative_numbers = true
    )]
    pub window: Option<Vec<f64>>,
    /// No table on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `railvib inspect`.
#[derive(Args)]
pub struct InspectArgs {
    /// The MCAP file, e.g. runs/<run>/telemetry.mcap.
    pub file: PathBuf,
}
