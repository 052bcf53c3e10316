//! `railvib` command line: thin wrapper over the library.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use railvib::config::RunConfig;
use railvib::coupling::in_process::RunEnd;
use railvib::run::{default_run_dir, execute, Progress};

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

#[derive(Subcommand)]
enum Command {
    /// Run a case and write its run folder.
    Run {
        #[command(flatten)]
        case: CaseArgs,
        /// Run folder (default runs/<name>-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar or summary.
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
    /// Print the resolved config (defaults filled in, overrides applied) and its stable step.
    Config {
        #[command(flatten)]
        case: CaseArgs,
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
    match real_main(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            // `{:#}` prints the whole cause chain on one line, without a backtrace.
            eprintln!("railvib: error: {e:#}");
            std::process::exit(2);
        }
    }
}

/// Runs the command; returns the exit status.
fn real_main(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Run { case, out, quiet } => {
            let cfg = case.load()?;
            let dir = out.unwrap_or_else(|| default_run_dir(&cfg));
            let interrupt = Arc::new(AtomicBool::new(false));
            {
                let flag = Arc::clone(&interrupt);
                ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
                    .context("cannot install the Ctrl-C handler")?;
            }
            let bar = if quiet {
                ProgressBar::hidden()
            } else {
                let b = ProgressBar::new(0);
                b.set_style(
                    ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({eta} left)",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                b
            };
            let sim = execute(&cfg, &dir, &Bar(bar), &interrupt)
                .with_context(|| format!("case `{}` did not run", cfg.name))?;
            let s = &sim.summary;
            if !quiet {
                let w = &s.wheels[0];
                let cf = &w.contact_force;
                println!("railvib: case {} → {}", cfg.name, dir.display());
                println!(
                    "  {} steps of {:.4e} s (stable limit {:.4e} s), {} DOFs, {} thread(s), {} kernel",
                    s.run.steps, s.run.time_step, s.run.stable_time_step, s.run.track.dofs, s.run.track.threads, s.run.track.kernel
                );
                println!(
                    "  wall {:.2} s (+{:.2} s set-up), real-time factor {:.4}",
                    s.run.wall_time, s.run.setup_time, s.run.real_time_factor
                );
                println!(
                    "  window {:.3}–{:.3} s at {:.2} m/s: contact force mean {:.3} kN ({:+.4} % of static), p-p {:.3} kN, RMS dyn {:.3} kN",
                    s.run.analysis_window[0],
                    s.run.analysis_window[1],
                    s.run.speed_in_window,
                    cf.stats.mean * 1e-3,
                    cf.mean_relative_to_static * 100.0,
                    cf.stats.peak_to_peak * 1e-3,
                    cf.stats.rms_dynamic * 1e-3
                );
                println!(
                    "  dominant {:.1} Hz ({:.3} kN), sleeper passing {:.1} Hz; wheel z mean {:.4} mm, p-p {:.4} mm",
                    cf.dominant_frequency,
                    cf.dominant_amplitude * 1e-3,
                    s.run.sleeper_passing_frequency,
                    w.wheel_displacement.mean * 1e3,
                    w.wheel_displacement.peak_to_peak * 1e3
                );
            }
            if sim.end == RunEnd::Interrupted {
                eprintln!(
                    "railvib: interrupted after {} of {} steps; outputs in {} are marked incomplete",
                    s.run.steps,
                    s.run.steps_planned,
                    dir.display()
                );
                return Ok(130);
            }
            Ok(0)
        }
        Command::Receptance { case, out, quiet } => {
            let cfg = case.load()?;
            let dir = out.unwrap_or_else(|| {
                let mut c = cfg.clone();
                c.name = format!("{}-receptance", cfg.name);
                default_run_dir(&c)
            });
            let sweep = railvib::frequency::sweep(&cfg)?;
            let summary = railvib::frequency::write(&cfg, &sweep, &dir).with_context(|| {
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
            Ok(0)
        }
    }
}
