//! `cdpr-wfw analyze`: the wrench-feasible voxel map of a config's grid, as CSV.

use super::plot::{standard_set_paths, StandardSet};
use super::ConfigSource;
use crate::cable::TensionModel;
use crate::error::{ConfigError, ConfigIssue, Error, Result};
use crate::export::meta::{fnv1a64, sidecar_path, RunMeta};
use crate::export::{check_distinct, commit_all, csv, write_json_into, Output, RunPath};
use crate::workspace::{
    fine_grid, refine, run_points, RowsChecksum, Shard, MAX_GRID_POINTS, MAX_REFINE_LEVELS,
};
use crate::workspace::{Analysis, Summary};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `analyze`.
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// Where the config comes from.
    pub source: ConfigSource,
    /// The CSV output (`-` for standard output).
    pub output: PathBuf,
    /// Also write the summary as JSON here.
    pub summary: Option<PathBuf>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Add the cable-model columns (needs an elastic tension model).
    pub cable_columns: bool,
    /// Add the capacity margin and tension factor columns.
    pub margin_columns: bool,
    /// Include the geometric term in the platform stiffness.
    pub geometric_stiffness: bool,
    /// Compute only this part of the grid (and write a sidecar for `merge`).
    pub shard: Option<Shard>,
    /// Refine the boundary by this many levels (`step / 2^levels`).
    pub refine: Option<u32>,
    /// Show a progress bar on standard error (when it is a terminal) for runs longer
    /// than about a second.
    pub progress: bool,
    /// Also draw the standard set of pictures into this directory (see
    /// [`super::standard_set`]); they are committed with the CSV.
    pub plot: Option<PathBuf>,
}

/// What `analyze` did.
#[derive(Debug)]
pub struct AnalyzeOutcome {
    /// The run's summary.
    pub summary: Summary,
    /// Warnings to show the user.
    pub warnings: Vec<String>,
    /// The pictures written by `plot`.
    pub pictures: Vec<PathBuf>,
}

/// The most worker threads `--threads` accepts. NB: threads beyond the cores only cost:
/// on 2 cores, the paper's grid at 5 cm (2197 points) takes 0.11 s with 2 threads,
/// 0.20 s with 256 and 9.2 s with 1024.
pub const MAX_THREADS: usize = 256;

/// The hash that identifies a run's rows: the effective config and the options that
/// change what the rows hold.
pub fn run_hash(config: &crate::Config, opts: &AnalyzeOptions) -> String {
    let mut text = format!(
        "{}\n# columns cable={} geometric_stiffness={}\n",
        config.canonical, opts.cable_columns, opts.geometric_stiffness
    );
    // NB: only when asked for, so that the hash of every other run stays as it was.
    if opts.margin_columns {
        text.push_str("# columns margin=true\n");
    }
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// The paths `analyze` reads and writes, for [`check_distinct`].
fn run_paths(opts: &AnalyzeOptions) -> Vec<RunPath> {
    let mut paths = vec![
        RunPath::input("CONFIG", &opts.source.path),
        RunPath::output("-o", &opts.output),
    ];
    if opts.shard.is_some() {
        paths.push(RunPath::output(
            "the sidecar of -o",
            &sidecar_path(&opts.output),
        ));
    }
    if let Some(p) = &opts.summary {
        paths.push(RunPath::output("--summary", p));
    }
    if let Some(dir) = &opts.plot {
        for p in standard_set_paths(&opts.output, dir) {
            paths.push(RunPath::output("--plot", &p));
        }
    }
    paths
}

/// Runs the analysis: every output is opened before the work and all are committed
/// together at its end, or none.
pub fn analyze(opts: &AnalyzeOptions) -> Result<AnalyzeOutcome> {
    check_distinct(&run_paths(opts))?;
    if opts.plot.is_some() && opts.output == Path::new("-") {
        return Err(Error::Usage(
            "--plot needs the voxel map in a file: give -o FILE.csv".into(),
        ));
    }
    let config = opts.source.load()?;
    let mut warnings = config.warnings.clone();
    let Some(grid) = config.grid.clone() else {
        return Err(Error::Config(ConfigError {
            file: opts.source.path.display().to_string(),
            issues: vec![ConfigIssue {
                key: "grid".into(),
                line: None,
                message: "analyze needs a [grid] table with x, y, z and step".into(),
            }],
        }));
    };
    let n = config.cable_count();
    warnings.extend(cable_count_message(&config));
    let elastic = config.cable.model != TensionModel::Rigid;
    if opts.cable_columns && !elastic {
        warnings.push(
            "--columns cable: the cable model is rigid, so there are no commanded lengths, elongations or stiffnesses; the columns are left out".into(),
        );
    }
    let columns = csv::Columns {
        cable: opts.cable_columns && elastic,
        margin: opts.margin_columns,
        closure: config.condition == crate::config::Condition::WrenchClosure,
    };
    let pool = thread_pool(opts.threads)?;
    if opts.shard.is_some() && opts.output == Path::new("-") {
        return Err(Error::Usage(
            "--shard needs -o FILE: the part's sidecar FILE.meta.json is written beside it".into(),
        ));
    }
    if let Some(levels) = opts.refine {
        if opts.shard.is_some() {
            return Err(Error::Usage(
                "--refine and --shard cannot be combined: a refinement depends on the whole grid"
                    .into(),
            ));
        }
        if !(1..=MAX_REFINE_LEVELS).contains(&levels) {
            return Err(Error::Usage(format!(
                "--refine must be in 1..={MAX_REFINE_LEVELS}, got {levels}"
            )));
        }
        let fine = fine_grid(&grid, levels);
        if fine.len() > MAX_GRID_POINTS.saturating_mul(1000) {
            return Err(Error::Usage(format!(
                "--refine {levels}: the finest lattice would have {} points",
                fine.len()
            )));
        }
    }
    let indices = opts.shard.map_or(0..grid.len(), |s| s.range(grid.len()));
    let mut out = Output::create(&opts.output)?;
    let meta_out = match opts.shard {
        Some(_) => Some(Output::create(&sidecar_path(&opts.output))?),
        None => None,
    };
    // NB: every output is opened before the run, so that an unwritable one fails it
    // before anything is replaced.
    let mut summary_out = opts
        .summary
        .as_ref()
        .map(|p| Output::create(p))
        .transpose()?;
    let pictures = match &opts.plot {
        Some(dir) => {
            if !matches!(out, Output::File { .. }) {
                return Err(Error::Usage(format!(
                    "--plot needs the voxel map in a regular file to draw it from; -o {} is not one",
                    opts.output.display()
                )));
            }
            let frame = crate::plot::Frame::from_config(&config, &file_name(&opts.source.path));
            Some(StandardSet::open(&opts.output, dir, Some(frame))?)
        }
        None => None,
    };
    let out_name = out.name();
    let io_err = |e: std::io::Error| Error::io("cannot write output", Path::new(&out_name), e);
    let header = csv::header(n, columns);
    out.write_all(header.as_bytes()).map_err(io_err)?;
    let analysis = Analysis::new(&config)
        .with_geometric_stiffness(opts.geometric_stiffness)
        .with_margin(opts.margin_columns);
    let writer = csv::CsvWriter::new(columns);
    let start = std::time::Instant::now();
    let refined = opts
        .refine
        .map(|levels| pool.install(|| refine(&analysis, &grid, levels)));
    // The points to write: the refinement's, or the grid's (or a shard of it).
    let (count, point_of): (u64, Box<dyn Fn(u64) -> [f64; 3] + Sync + '_>) = match &refined {
        Some((fine, keys, _)) => (
            keys.len() as u64,
            Box::new(move |i| fine.point(keys[i as usize])),
        ),
        None => {
            let (first, grid) = (indices.start, &grid);
            (
                indices.end - first,
                Box::new(move |i| grid.point(first + i)),
            )
        }
    };
    let progress = Progress::new(opts.progress, count);
    let mut checksum = RowsChecksum::default();
    let mut summary = pool.install(|| {
        run_points(
            &analysis,
            count,
            &point_of,
            |block| writer.format_block(block, &config),
            |records, text| {
                progress.advance(records.len());
                text.iter()
                    .try_for_each(|t| {
                        checksum.update(t.as_bytes());
                        out.write_all(t.as_bytes())
                    })
                    .map_err(io_err)
            },
        )
    })?;
    drop(point_of);
    if let Some((_, _, stats)) = refined {
        // NB: a refinement's time includes its boundary search.
        summary.wall_seconds = start.elapsed().as_secs_f64();
        summary.points_per_second = summary.points as f64 / summary.wall_seconds.max(1e-9);
        summary.refine = Some(stats);
    }
    summary.set_volume(&grid);
    progress.finish();
    let mut drawn = Vec::new();
    let mut created_dir = None;
    if let Some(set) = pictures {
        let staged = out.staged_path()?.ok_or_else(|| {
            Error::Internal("the voxel map is not staged in a file to draw from".into())
        })?;
        let (pics, plot_warnings, dir) = set.draw(&staged)?;
        warnings.extend(plot_warnings);
        drawn = pics;
        created_dir = Some(dir);
    }
    let mut outputs = vec![out];
    if let (Some(shard), Some(mut mout)) = (opts.shard, meta_out) {
        let meta = RunMeta {
            tool: "cdpr-wfw".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            config_hash: run_hash(&config, opts),
            grid_points: grid.len(),
            shard,
            rows: [indices.start, indices.end],
            header: header.trim_end().to_string(),
            rows_checksum: checksum.hex(),
        };
        write_json_into(&mut mout, &sidecar_path(&opts.output), &meta)?;
        outputs.push(mout);
    }
    if let (Some(path), Some(sout)) = (&opts.summary, summary_out.as_mut()) {
        write_json_into(sout, path, &summary)?;
    }
    outputs.extend(summary_out);
    let pictures: Vec<PathBuf> = drawn.iter().map(|(p, _)| p.clone()).collect();
    outputs.extend(drawn.into_iter().map(|(_, o)| o));
    commit_all(outputs)?;
    if let Some(dir) = created_dir {
        dir.keep();
    }
    Ok(AnalyzeOutcome {
        summary,
        warnings,
        pictures,
    })
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// What to tell the user about a robot of fewer than 7 cables, if anything. With every
/// anchor at the centre of mass the platform is a point mass: the moment rows of the structure
/// matrix vanish and the map is the translational workspace, which is meaningful. A
/// rigid body with fewer than 7 cables cannot resist every wrench (MODEL.md 5), so the
/// message says what to do instead.
pub fn cable_count_message(config: &crate::Config) -> Option<String> {
    let n = config.cable_count();
    if n >= 7 {
        return None;
    }
    let first = config.routes.first()?.anchor;
    // NB: a tolerance relative to the frame's size: anchors given as the same numbers
    // coincide exactly, a real platform's differ by millimetres.
    let scale = config
        .routes
        .iter()
        .map(|r| r.pulley.point.norm().max(r.anchor.norm()))
        .fold(1.0, f64::max);
    // NB: the common anchor must be the centre of mass too: elsewhere the weight has a
    // moment about it that no cable force can balance.
    let point_mass = config
        .routes
        .iter()
        .all(|r| (r.anchor - first).norm() <= 1e-9 * scale)
        && (config.platform.com - first).norm() <= 1e-9 * scale;
    Some(if point_mass {
        format!(
            "{n} cables with one common anchor point: the platform is a point mass (moments vanish), so the map is its translational workspace"
        )
    } else {
        format!(
            "{n} cables: a rigid platform (6 DOF) needs at least 7 cables for a wrench-feasible workspace, so few or no points will be feasible; \
             for a crane, put every anchor at the centre of mass (a point mass); an under-actuated analysis is planned"
        )
    })
}

/// A rayon pool of `threads` workers (all cores when `None`).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    match threads {
        Some(0) => return Err(Error::Usage("--threads must be at least 1".into())),
        Some(t) if t > MAX_THREADS => {
            return Err(Error::Usage(format!(
                "--threads {t}: at most {MAX_THREADS} worker threads (the default is one per core)"
            )))
        }
        _ => {}
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Internal(format!("cannot start worker threads: {e}")))
}

/// A progress bar that appears only on a terminal and only once a run has taken about
/// a second, so short runs and pipelines see nothing but the summary.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: std::time::Instant,
}

impl Progress {
    fn new(wanted: bool, points: u64) -> Self {
        use std::io::IsTerminal;
        let bar = (wanted && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(points),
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

    fn advance(&self, n: usize) {
        if let Some(bar) = &self.bar {
            if bar.is_hidden() && self.start.elapsed().as_secs_f64() > 1.0 {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.inc(n as u64);
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
