//! The `cdpr-wfw` binary: parse arguments, call the library, report, set the exit code
//! (0 success, 1 internal failure, 2 bad input, 130 interrupted).
//!
//! Nothing here panics on a write error: standard output is written with its errors
//! handled (a failed write is exit 2 with a message, a broken pipe is exit 0, as in
//! ripgrep), and a message that cannot be written to standard error is dropped without
//! changing the exit code of the run.

mod cli;

use cdpr_wfw::commands::{
    self, AnalyzeOptions, ConfigSource, ExportOptions, PlotOptions, PoseOptions,
};
use cdpr_wfw::compare;
use cdpr_wfw::export::{check_distinct, write_json, RunPath};
use cdpr_wfw::{Error, Result};
use clap::Parser;
use cli::{Cli, Command, ConfigArgs};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set before `main` when the process started with standard output closed (`>&-`).
/// NB: the Rust runtime reopens a closed standard output on `/dev/null` before `main`,
/// so writes to it would succeed and vanish; this is the only moment to tell.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

#[cfg(target_os = "linux")]
#[used]
#[link_section = ".init_array"]
static NOTE_CLOSED_STDOUT: extern "C" fn() = {
    extern "C" fn note() {
        use std::os::fd::AsFd;
        // NB: duplicating a closed descriptor fails (EBADF); nothing is opened on it.
        let closed = std::io::stdout().as_fd().try_clone_to_owned().is_err();
        STDOUT_CLOSED.store(closed, Ordering::Relaxed);
    }
    note
};

const CLOSED_STDOUT: &str = "error: standard output is closed, so nothing this command writes to it would be seen: open it, or give -o FILE";

/// Writes a line to standard error. NB: a message that cannot be written (`2>/dev/full`,
/// a closed descriptor) is dropped: it must not turn a successful run into a failure,
/// nor a failure into a panic.
fn say(line: &str) {
    say_raw(&format!("{line}\n"));
}

/// Writes `text` as it is to standard error, dropping it on an error like [`say`].
fn say_raw(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|_| err.flush());
}

/// Writes `text` to standard output: a write error is an error of the run (exit 2),
/// a reader that went away (broken pipe) is not.
fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .or_else(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                Ok(())
            } else {
                Err(e)
            }
        })
        .map_err(|e| Error::io("cannot write", Path::new("standard output"), e))
}

/// True if the command writes to standard output.
fn uses_stdout(command: &Command) -> bool {
    let dash = |p: &Path| p == Path::new("-");
    match command {
        Command::Analyze(a) => {
            a.output.as_deref().is_none_or(dash) || a.summary.as_deref().is_some_and(dash)
        }
        Command::Sweep(s) => dash(&s.output),
        Command::Pose(_) | Command::Compare(_) => true,
        Command::Merge(m) => dash(&m.output),
        Command::Fit(f) => {
            f.output.as_deref().is_some_and(dash) || f.report.as_deref().is_some_and(dash)
        }
        Command::Dma(d) => d.report.as_deref().is_some_and(dash),
        Command::Simulate(s) => dash(&s.output),
        Command::SimulateDma(s) => dash(&s.output),
        Command::Plot(p) => dash(&p.output),
        Command::Export(e) => dash(&e.vtk),
    }
}

/// The voxel map's destination: `-o`, or standard output when it is not a terminal.
/// NB: a grid is thousands of CSV rows; on a terminal they bury the summary, so
/// printing them there takes an explicit `-o -`.
fn analyze_output(given: Option<PathBuf>) -> Result<PathBuf> {
    use std::io::IsTerminal;
    match given {
        Some(p) => Ok(p),
        None if std::io::stdout().is_terminal() => Err(Error::Usage(
            "analyze writes the voxel map as CSV, one row per grid point, and standard output is a terminal: give -o FILE.csv, or -o - to print it here".into(),
        )),
        None => Ok(PathBuf::from("-")),
    }
}

fn source(c: ConfigArgs) -> ConfigSource {
    let mut sets = c.sets;
    if let Some(m) = c.solver {
        sets.push(format!("solver.method=\"{m}\""));
    }
    ConfigSource {
        path: c.config,
        sets,
        accel: c.accel,
        strict: c.strict,
    }
}

fn run(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Analyze(a) => {
            let output = match (&a.output, &a.plot) {
                // NB: --plot without -o gets the message about --plot, not the terminal.
                (None, Some(_)) => PathBuf::from("-"),
                _ => analyze_output(a.output)?,
            };
            let opts = AnalyzeOptions {
                source: source(a.config),
                output,
                summary: a.summary,
                threads: a.threads,
                cable_columns: a.columns.contains(&cli::ColumnGroup::Cable),
                margin_columns: a.columns.contains(&cli::ColumnGroup::Margin),
                geometric_stiffness: a.geometric_stiffness,
                shard: a.shard,
                progress: !a.quiet,
                refine: a.refine,
                plot: a.plot.clone(),
            };
            let outcome = commands::analyze(&opts)?;
            for w in outcome.warnings {
                say(&format!("warning: {w}"));
            }
            if !a.quiet {
                say(&outcome.summary.line());
                if let Some(dir) = &a.plot {
                    say(&format!(
                        "wrote {} pictures to {}",
                        outcome.pictures.len(),
                        dir.display()
                    ));
                }
            }
        }
        Command::Plot(p) => {
            let opts = PlotOptions {
                input: p.input,
                output: p.output,
                slice: p.slice,
                view: p.view,
                section: p.section,
                color: p.color,
                frame: p.frame.map(|path| ConfigSource {
                    path,
                    ..ConfigSource::default()
                }),
                size: p.size,
                range: p.range,
            };
            commands::plot(&opts)?;
        }
        Command::Export(e) => {
            let opts = ExportOptions {
                input: e.input,
                vtk: e.vtk,
            };
            commands::export(&opts)?;
        }
        Command::Pose(p) => {
            let opts = PoseOptions {
                source: source(p.config),
                at: p.at,
                geometric_stiffness: p.geometric_stiffness,
            };
            let report = commands::pose(&opts)?;
            if p.compare_models && report.cable_model == "rigid" {
                return Err(Error::Usage(
                    "--compare-models compares the commanded lengths of the linear and log cable models, and this config's cable is rigid: give an elastic model, e.g. --set cable.model=log (with cable.modulus or a DMA table)".into(),
                ));
            }
            if p.json {
                let text = serde_json::to_string_pretty(&report)
                    .map_err(|e| cdpr_wfw::Error::Internal(e.to_string()))?;
                emit(&format!("{text}\n"))?;
            } else {
                emit(&report.to_text(p.compare_models))?;
            }
        }
        Command::Compare(c) => {
            let mut paths = vec![
                RunPath::input("REFERENCE", &c.reference),
                RunPath::input("NEW", &c.new),
            ];
            if let Some(r) = &c.report {
                paths.push(RunPath::output("--report", r));
            }
            check_distinct(&paths)?;
            let opts = compare::CompareOptions {
                tension_tol: c.tension_tol,
                rel_tol: c.rel_tol,
                max_flips: c.max_flips,
            };
            let report = match compare::compare_files(&c.reference, &c.new, &opts) {
                Ok(r) => r,
                Err(e) => {
                    say(&format!("error: {e}"));
                    return Ok(e.exit_code() as u8);
                }
            };
            let mut table = Vec::new();
            report
                .write_table(&mut table)
                .map_err(|e| Error::Internal(format!("cannot format the comparison: {e}")))?;
            emit(&String::from_utf8_lossy(&table))?;
            if let Some(path) = &c.report {
                write_json(path, &report.to_json())?;
            }
            return Ok(report.exit_code() as u8);
        }
        Command::Merge(m) => {
            let rows = commands::merge(&commands::MergeOptions {
                parts: m.parts,
                output: m.output.clone(),
            })?;
            say(&format!("merged {rows} rows into {}", m.output.display()));
        }
        Command::Sweep(s) => {
            if s.config.accel.is_some() {
                return Err(Error::Usage(
                    "sweep takes its accelerations from --accel-along and --magnitudes; --accel would be ignored: drop it".into(),
                ));
            }
            let rows = commands::sweep(&commands::SweepOptions {
                source: source(s.config),
                direction: s.accel_along,
                magnitudes: s.magnitudes,
                output: s.output,
                threads: s.threads,
            })?;
            say(&format!("{rows} sweep rows"));
        }
        Command::Fit(f) => {
            let out = commands::fit(&commands::FitOptions {
                config: f.config,
                measurements: f.measurements,
                output: f.output,
                report: f.report,
            })?;
            say_raw(&out.table);
        }
        Command::Dma(d) => {
            let out = commands::dma(&commands::DmaOptions {
                series: d.series,
                settings: cdpr_wfw::fit::dma::DmaSettings {
                    frequency: d.frequency,
                    sample_length: d.sample_length,
                    diameter: d.diameter,
                },
                report: d.report,
            })?;
            say_raw(&out.table);
        }
        Command::Simulate(s) => {
            let opts = cdpr_wfw::simulate::SimulateOptions {
                poses: s.poses,
                seed: s.seed,
                noise_length: s.noise_length,
                noise_tension: s.noise_tension,
                tensions: !s.no_tensions,
            };
            commands::simulate(&s.truth, &opts, &s.output)?;
        }
        Command::SimulateDma(s) => {
            commands::simulate_dma(
                &s.truth,
                s.seed,
                s.noise_force,
                s.noise_elongation,
                &s.output,
            )?;
        }
    }
    Ok(0)
}

/// Exit code of a run ended by SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells do).
const INTERRUPTED: i32 = 130;

/// Parses the arguments. NB: clap prints `--help` and `--version` itself and ignores a
/// failed write; off a terminal they are written here, so `--help > /dev/full` fails.
fn parse_args() -> std::result::Result<Cli, ExitCode> {
    use std::io::IsTerminal;
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) if !e.use_stderr() && !std::io::stdout().is_terminal() => {
            if STDOUT_CLOSED.load(Ordering::Relaxed) {
                say(CLOSED_STDOUT);
                return Err(ExitCode::from(2));
            }
            match emit(&e.render().to_string()) {
                Ok(()) => Err(ExitCode::SUCCESS),
                Err(err) => {
                    say(&format!("error: {err}"));
                    Err(ExitCode::from(2))
                }
            }
        }
        Err(e) => e.exit(),
    }
}

fn main() -> ExitCode {
    let cli = match parse_args() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    if STDOUT_CLOSED.load(Ordering::Relaxed) && uses_stdout(&cli.command) {
        say(CLOSED_STDOUT);
        return ExitCode::from(2);
    }
    // NB: a signal ends the process without running destructors: remove the temporary
    // files of unfinished outputs here, so an interrupted run leaves nothing behind.
    if let Err(e) = ctrlc::set_handler(|| {
        cdpr_wfw::export::remove_unfinished();
        say("interrupted: unfinished output files removed");
        std::process::exit(INTERRUPTED);
    }) {
        say(&format!("warning: cannot handle interruption ({e}); an interrupted run may leave a temporary file"));
    }
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            say(&format!("error: {e}"));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
