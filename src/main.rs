//! The `cdpr-wfw` binary: parse arguments, call the library, report, set the exit code
//! (0 success, 1 internal failure, 2 bad input, 130 interrupted).
//!
//! Nothing here panics on a write error: standard output is written with its errors
//! handled (a failed write is exit 2 with a message, a broken pipe is exit 0, as in
//! ripgrep), and a message that cannot be written to standard error is dropped without
//! changing the exit code of the run.

mod cli;

use cdpr_wfw::commands::{
    self, AnalyzeOptions, ConfigSource, ExportOptions, Extent, PlotOptions, PoseOptions,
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

/// Why a run failed: an error of the library, or a command line the binary refuses
/// before calling it (options that cannot go together, a value it cannot parse).
#[derive(Debug)]
enum Failure {
    Library(Error),
    Usage(String),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Library(e)
    }
}

impl Failure {
    /// What to print after `error: `.
    fn message(&self) -> String {
        match self {
            Failure::Library(e) => e.render(&flag),
            Failure::Usage(m) => m.clone(),
        }
    }

    /// Exit code: the library's for its errors, 2 (bad input) for the command line.
    fn exit_code(&self) -> u8 {
        match self {
            Failure::Library(e) => e.exit_code() as u8,
            Failure::Usage(_) => 2,
        }
    }
}

/// How the binary writes a library option name: `threads` is `--threads`, and the
/// output file is `-o`.
fn flag(name: &str) -> String {
    match name {
        "output" => "-o".into(),
        n => format!("--{n}"),
    }
}

/// The combinations of options the commands refuse, checked here, in one place,
/// before any work.
fn check_combinations(command: &Command) -> std::result::Result<(), Failure> {
    let usage = |m: &str| Err(Failure::Usage(m.into()));
    let stdout = |o: &Option<PathBuf>| o.as_deref().is_none_or(|p| p == Path::new("-"));
    match command {
        Command::Analyze(a) if a.certify.is_some() => {
            // NB: a box map has its own columns and proof; none of these options has a
            // meaning for it.
            let refused = [
                ("--refine", a.refine.is_some()),
                ("--plot", a.plot.is_some()),
                ("--columns", !a.columns.is_empty()),
                ("--largest-tilt", a.largest_tilt.is_some()),
                ("--geometric-stiffness", a.geometric_stiffness),
                ("--uncertainty", a.uncertainty.is_some()),
                ("--samples", a.samples.is_some()),
                ("--seed", a.seed.is_some()),
                ("--confidence", a.confidence.is_some()),
                ("--uncertainty-method", a.uncertainty_method.is_some()),
                ("--k", a.k.is_some()),
            ];
            if a.shard.is_some() {
                return usage("--certify and --shard cannot be combined: a box map is computed whole (shards and `merge` of box maps are not supported, docs/certify.md); run --certify without --shard");
            }
            if let Some((flag, _)) = refused.iter().find(|(_, g)| *g) {
                return usage(&format!(
                    "--certify and {flag} cannot be combined: the certified box map has its own columns and covers the fixed orientation's wrench-feasible workspace only"
                ));
            }
        }
        Command::Analyze(a) => {
            if a.plot.is_some() && stdout(&a.output) {
                return usage("--plot needs the voxel map in a file: give -o FILE.csv");
            }
            if a.refine.is_some() && a.shard.is_some() {
                return usage(
                    "--refine and --shard cannot be combined: a refinement depends on the whole grid",
                );
            }
            if a.shard.is_some() && stdout(&a.output) {
                return usage(
                    "--shard needs -o FILE: the part's sidecar FILE.meta.json is written beside it",
                );
            }
            let given = [
                ("--samples", a.samples.is_some()),
                ("--seed", a.seed.is_some()),
                ("--confidence", a.confidence.is_some()),
                ("--uncertainty-method", a.uncertainty_method.is_some()),
                ("--k", a.k.is_some()),
            ];
            if a.uncertainty.is_none() {
                if let Some((flag, _)) = given.iter().find(|(_, g)| *g) {
                    return usage(&format!(
                        "{flag} is an option of --uncertainty REPORT.json: give the fit's report"
                    ));
                }
            } else if a.refine.is_some() {
                return usage("--uncertainty and --refine cannot be combined: the robust workspace is counted on the grid's voxels");
            }
            let linear = a.uncertainty_method == Some(cli::UncertaintyMethodArg::Linear);
            if linear {
                if let Some((flag, _)) = given[..3].iter().find(|(_, g)| *g) {
                    return usage(&format!(
                        "{flag} is for --uncertainty-method sampled; the linear method is deterministic and robust at margin - k sigma > 0 (--k)"
                    ));
                }
            } else if a.k.is_some() {
                return usage("--k is for --uncertainty-method linear; the sampled method is robust at p_feasible >= --confidence");
            }
        }
        Command::Plot(p) => {
            if p.slice.is_some() && p.view.is_some() {
                return usage("--slice and --view: a picture is a slice or a 3D view, give one");
            }
            if p.slice.is_some()
                && p.section
                    .as_deref()
                    .is_some_and(|s| s.trim() != "full" && s.trim() != "none")
            {
                return usage(
                    "--section: sections are for 3D views; a slice already shows the inside",
                );
            }
        }
        _ => {}
    }
    Ok(())
}

/// The `plot` arguments as what to draw.
fn plot_spec(p: &cli::PlotArgs) -> std::result::Result<cdpr_wfw::plot::PlotSpec, Failure> {
    use cdpr_wfw::plot::{Kind, PlotSpec, Section, View, DEFAULT_SIZE};
    let usage = Failure::Usage;
    let kind = match (&p.slice, &p.view) {
        (Some(s), _) => Kind::Slice(cli::parse_slice(s).map_err(usage)?),
        (None, Some(v)) => Kind::View(cli::parse_view(v).map_err(usage)?),
        (None, None) => Kind::View(View::Iso),
    };
    Ok(PlotSpec {
        kind,
        section: match &p.section {
            Some(s) => cli::parse_section(s).map_err(usage)?,
            None => Section::Full,
        },
        coloring: cli::parse_coloring(p.color.as_deref().unwrap_or("max_tension")),
        frame: None,
        size: match &p.size {
            Some(s) => cli::parse_size(s).map_err(usage)?,
            None => DEFAULT_SIZE,
        },
        range: p
            .range
            .as_deref()
            .map(cli::parse_range)
            .transpose()
            .map_err(usage)?,
    })
}

/// A progress bar that appears only on a terminal and only once a run has taken about
/// a second, so short runs and pipelines see nothing but the summary.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: std::time::Instant,
}

impl Progress {
    fn new(wanted: bool) -> Self {
        use std::io::IsTerminal;
        let bar = (wanted && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                None,
                indicatif::ProgressDrawTarget::hidden(),
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {human_pos}/{human_len} points, {rate}, {eta} left",
            ) {
                bar.set_style(style.with_key(
                    "rate",
                    |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.0} points/s", s.per_sec());
                    },
                ));
            }
            bar
        });
        Progress {
            bar,
            start: std::time::Instant::now(),
        }
    }

    /// `done` of `total` points are written.
    fn at(&self, done: u64, total: u64) {
        if let Some(bar) = &self.bar {
            if bar.length() != Some(total) {
                bar.set_length(total);
            }
            if bar.is_hidden() && self.start.elapsed().as_secs_f64() > 1.0 {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position(done);
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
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
        Command::Import(cli::ImportCommand::Caspr(i)) => dash(&i.output),
        Command::Trajectory(t) => dash(&t.output) || t.summary.as_deref().is_some_and(dash),
    }
}

/// The voxel map's destination: `-o`, or standard output when it is not a terminal.
/// NB: a grid is thousands of CSV rows; on a terminal they bury the summary, so
/// printing them there takes an explicit `-o -`.
fn analyze_output(given: Option<PathBuf>) -> std::result::Result<PathBuf, Failure> {
    use std::io::IsTerminal;
    match given {
        Some(p) => Ok(p),
        None if std::io::stdout().is_terminal() => Err(Failure::Usage(
            "analyze writes the voxel map as CSV, one row per grid point, and standard output is a terminal: give -o FILE.csv, or -o - to print it here".into(),
        )),
        None => Ok(PathBuf::from("-")),
    }
}

fn source(c: ConfigArgs, accel: Option<[f64; 3]>) -> ConfigSource {
    ConfigSource {
        path: c.config,
        sets: c.sets,
        solver: c.solver,
        accel,
        strict: c.strict,
    }
}

fn run(cli: Cli) -> std::result::Result<u8, Failure> {
    check_combinations(&cli.command)?;
    match cli.command {
        Command::Analyze(a) if a.certify.is_some() => {
            let opts = cdpr_wfw::certify::run::CertifyOptions {
                source: source(a.config, a.accel),
                output: analyze_output(a.output)?,
                summary: a.summary,
                threads: a.threads,
                depth: a.certify.unwrap_or_default(),
            };
            let progress = Progress::new(!a.quiet);
            let summary =
                cdpr_wfw::certify::run::run(&opts, &|done, total| progress.at(done, total));
            progress.finish();
            let summary = summary?;
            if summary.grid_feasible_in_out > 0 || summary.grid_infeasible_in_in > 0 {
                say(&format!(
                    "warning: the grid's point analysis disagrees with the proof: {} feasible points in `out` boxes, {} points not feasible in `in` boxes (a tolerance of the point analysis, or a bug: please report it)",
                    summary.grid_feasible_in_out, summary.grid_infeasible_in_in
                ));
            }
            if !a.quiet {
                say(&summary.line());
            }
        }
        Command::Analyze(a) => {
            let output = match (&a.output, &a.plot) {
                // NB: --plot without -o gets the message about --plot, not the terminal.
                (None, Some(_)) => PathBuf::from("-"),
                _ => analyze_output(a.output)?,
            };
            let opts = AnalyzeOptions {
                source: source(a.config, a.accel),
                output,
                summary: a.summary,
                threads: a.threads,
                cable_columns: a.columns.contains(&cli::ColumnGroup::Cable),
                interference_columns: a.columns.contains(&cli::ColumnGroup::Interference),
                margin_columns: a.columns.contains(&cli::ColumnGroup::Margin),
                geometric_stiffness: a.geometric_stiffness,
                largest_tilt: a.largest_tilt.map(Into::into),
                extent: match (a.shard, a.refine) {
                    (Some(shard), _) => Extent::Shard(shard),
                    (None, Some(levels)) => Extent::Refine(levels),
                    (None, None) => Extent::Grid,
                },
                plot: a.plot.clone(),
                uncertainty: a.uncertainty.clone().map(|report| {
                    cdpr_wfw::uncertainty::UncertaintyOptions {
                        report,
                        samples: a.samples.unwrap_or(cdpr_wfw::uncertainty::DEFAULT_SAMPLES),
                        seed: a.seed.unwrap_or(0),
                        confidence: a.confidence,
                        method: match a.uncertainty_method {
                            Some(cli::UncertaintyMethodArg::Linear) => {
                                cdpr_wfw::uncertainty::Method::Linear
                            }
                            _ => cdpr_wfw::uncertainty::Method::Sampled,
                        },
                        k: a.k.unwrap_or(3.0),
                    }
                }),
            };
            let progress = Progress::new(!a.quiet);
            let outcome = commands::analyze(&opts, &|done, total| progress.at(done, total));
            progress.finish();
            let outcome = outcome?;
            for w in outcome.warnings {
                say(&format!("warning: {w}"));
            }
            if outcome.cable_columns_dropped {
                say("warning: --columns cable: the cable model is rigid, so there are no commanded lengths, elongations or stiffnesses; the columns are left out");
            }
            for w in outcome.picture_warnings {
                say(&format!("warning: --plot: {w}"));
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
        Command::Plot(p) if cdpr_wfw::certify::boxmap::is_box_map(&p.input) => {
            let refused = [
                ("--view", p.view.is_some()),
                ("--section", p.section.is_some()),
                ("--color", p.color.is_some()),
                ("--frame", p.frame.is_some()),
                ("--range", p.range.is_some()),
            ];
            if let Some((name, _)) = refused.iter().find(|(_, given)| *given) {
                return Err(Failure::Usage(format!(
                    "{name}: {} is a box map (xmin,xmax,...), drawn as a slice of in/undecided/out boxes only: give --slice AXIS=VALUE, and --size if wanted",
                    p.input.display()
                )));
            }
            let Some(slice) = &p.slice else {
                return Err(Failure::Usage(format!(
                    "--slice: {} is a box map (xmin,xmax,...), drawn as a slice: give --slice AXIS=VALUE, e.g. --slice z=0.4",
                    p.input.display()
                )));
            };
            let opts = commands::BoxPlotOptions {
                slice: cli::parse_slice(slice).map_err(Failure::Usage)?,
                size: match &p.size {
                    Some(s) => cli::parse_size(s).map_err(Failure::Usage)?,
                    None => cdpr_wfw::plot::DEFAULT_SIZE,
                },
                input: p.input,
                output: p.output,
            };
            let n = commands::plot_boxes(&opts)?;
            say(&format!(
                "drew the {n} boxes the plane crosses to {}",
                opts.output.display()
            ));
        }
        Command::Plot(p) => {
            let opts = PlotOptions {
                spec: plot_spec(&p)?,
                input: p.input,
                output: p.output,
                frame: p.frame.map(|path| ConfigSource {
                    path,
                    ..ConfigSource::default()
                }),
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
                source: source(p.config, p.accel),
                at: p.at,
                geometric_stiffness: p.geometric_stiffness,
                compare_models: p.compare_models,
                distribution: (p.distribution, p.reference_tension),
            };
            let report = commands::pose(&opts)?;
            for w in &report.warnings {
                say(&format!("warning: {w}"));
            }
            if p.compare_models && report.cable_model == "rigid" {
                return Err(Failure::Usage(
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
        Command::Compare(c) if cdpr_wfw::certify::boxmap::is_box_map(&c.reference) => {
            use cdpr_wfw::certify::boxmap::{compare_grid, BoxMap};
            let mut paths = vec![
                RunPath::input("REFERENCE", &c.reference),
                RunPath::input("NEW", &c.new),
            ];
            if let Some(r) = &c.report {
                paths.push(RunPath::output("report", r));
            }
            check_distinct(&paths)?;
            if cdpr_wfw::certify::boxmap::is_box_map(&c.new) {
                return Err(Failure::Usage(format!(
                    "NEW: {} is a box map too; a box map is compared with a point grid: compare BOXES.csv GRID.csv",
                    c.new.display()
                )));
            }
            let boxes = BoxMap::read_file(&c.reference)?;
            let grid = cdpr_wfw::plot::VoxelMap::read_file(&c.new)?;
            let r = compare_grid(&boxes, &grid);
            let mut text = format!(
                "{} grid points of {} inside the box map {}\n\
                 feasible points in out boxes: {} (must be 0)\n\
                 infeasible points in in boxes: {} (must be 0)\n\
                 feasible points in undecided boxes: {} of {}\n",
                r.points,
                c.new.display(),
                c.reference.display(),
                r.feasible_in_out.len(),
                r.infeasible_in_in.len(),
                r.feasible_in_undecided,
                r.in_undecided
            );
            for (what, list) in [
                ("feasible in an out box", &r.feasible_in_out),
                ("infeasible in an in box", &r.infeasible_in_in),
            ] {
                for p in list.iter().take(10) {
                    text.push_str(&format!("  {what}: ({}, {}, {})\n", p[0], p[1], p[2]));
                }
            }
            text.push_str(if r.passed() {
                "PASS: the grid agrees with the proof\n"
            } else {
                "FAIL: the grid contradicts the proof\n"
            });
            emit(&text)?;
            if let Some(path) = &c.report {
                let pts =
                    |l: &[[f64; 3]]| l.iter().map(|p| serde_json::json!(p)).collect::<Vec<_>>();
                write_json(
                    path,
                    &serde_json::json!({
                        "points": r.points,
                        "feasible_in_out": pts(&r.feasible_in_out),
                        "infeasible_in_in": pts(&r.infeasible_in_in),
                        "feasible_in_undecided": r.feasible_in_undecided,
                        "in_undecided": r.in_undecided,
                        "passed": r.passed(),
                    }),
                )?;
            }
            return Ok(if r.passed() { 0 } else { 1 });
        }
        Command::Compare(c) => {
            let mut paths = vec![
                RunPath::input("REFERENCE", &c.reference),
                RunPath::input("NEW", &c.new),
            ];
            if let Some(r) = &c.report {
                paths.push(RunPath::output("report", r));
            }
            check_distinct(&paths)?;
            let opts = compare::CompareOptions {
                tension_tol: c.tension_tol,
                rel_tol: c.rel_tol,
                max_flips: c.max_flips,
            };
            // NB: unusable input is an error of exit code 2, as for every command;
            // 1 is left to a regression.
            let report = compare::compare_files(&c.reference, &c.new, &opts)?;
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
            let rows = commands::sweep(&commands::SweepOptions {
                source: source(s.config, None),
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
                settings: cdpr_wfw::fit::settings::FitSettings {
                    holdout: f.holdout,
                    bounds: f.bounds,
                    priors: f.priors,
                    calibration: f.calibration,
                    noise_length: f.noise_length,
                    noise_tension: f.noise_tension,
                    only: f.only,
                    exclude: f.exclude,
                    fix: f.fix,
                    relative_encoders: f.relative_encoders.then_some(true),
                },
            })?;
            say_raw(if f.verbose { &out.details } else { &out.table });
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
            let poses = commands::simulate(&s.truth, &opts, &s.output)?;
            say(&format!(
                "{poses} poses simulated from {} written to {}",
                s.truth.display(),
                s.output.display()
            ));
        }
        Command::SimulateDma(s) => {
            commands::simulate_dma(
                &s.truth,
                s.seed,
                s.noise_force,
                s.noise_elongation,
                &s.output,
            )?;
            say(&format!(
                "a DMA series simulated from {} written to {}",
                s.truth.display(),
                s.output.display()
            ));
        }
        Command::Import(cli::ImportCommand::Caspr(i)) => {
            let out = commands::import_caspr(&commands::ImportCasprOptions {
                bodies: i.bodies,
                cables: i.cables,
                cable_set: i.cable_set,
                output: i.output.clone(),
            })?;
            for n in &out.model.notes {
                say(&format!("note: not carried over: {n}"));
            }
            say(&format!(
                "imported {} cables of cable set `{}` into {}",
                out.model.cables.len(),
                out.model.cable_set,
                if i.output == Path::new("-") {
                    "standard output".to_string()
                } else {
                    i.output.display().to_string()
                }
            ));
        }
        Command::Trajectory(t) => {
            if !(1..=20).contains(&t.between_depth) {
                return Err(Failure::Usage(format!(
                    "--between-depth {}: expected 1 to 20 halvings of a segment",
                    t.between_depth
                )));
            }
            let out = commands::trajectory(&commands::TrajectoryOptions {
                source: source(t.config, None),
                path: t.path,
                output: t.output,
                summary: t.summary,
                plot: t.plot,
                settings: cdpr_wfw::trajectory::Settings {
                    distribution: t.distribution,
                    reference_tension: t.reference_tension,
                    margin: t.columns.contains(&cli::TrajectoryColumns::Margin),
                    between: t.between,
                    between_depth: t.between_depth,
                },
            })?;
            for w in &out.warnings {
                say(&format!("warning: {w}"));
            }
            if !t.quiet {
                say(&out.summary.text());
            }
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
            say(&format!("error: {}", e.message()));
            ExitCode::from(e.exit_code())
        }
    }
}
