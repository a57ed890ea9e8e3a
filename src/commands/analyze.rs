//! `cdpr-wfw analyze`: the wrench-feasible voxel map of a config's grid, as CSV.

use super::ConfigSource;
use crate::cable::TensionModel;
use crate::error::{ConfigError, ConfigIssue, Error, Result};
use crate::export::meta::{fnv1a64, sidecar_path, RunMeta};
use crate::export::{csv, write_json_to, Output};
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
    /// Include the geometric term in the platform stiffness.
    pub geometric_stiffness: bool,
    /// Compute only this part of the grid (and write a sidecar for `merge`).
    pub shard: Option<Shard>,
    /// Refine the boundary by this many levels (`step / 2^levels`).
    pub refine: Option<u32>,
    /// Show a progress bar on standard error (when it is a terminal) for runs longer
    /// than about a second.
    pub progress: bool,
}

/// The hash that identifies a run's rows: the effective config and the options that
/// change what the rows hold.
pub fn run_hash(config: &crate::Config, opts: &AnalyzeOptions) -> String {
    let text = format!(
        "{}\n# columns cable={} geometric_stiffness={}\n",
        config.canonical, opts.cable_columns, opts.geometric_stiffness
    );
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// Runs the analysis; returns the summary and the warnings to show the user.
pub fn analyze(opts: &AnalyzeOptions) -> Result<(Summary, Vec<String>)> {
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
    if n < 7 {
        warnings.push(format!(
            "{n} cables: fewer than 7 cannot fully constrain the 6 degrees of freedom of the platform, so few or no points will be wrench-feasible"
        ));
    }
    let elastic = config.cable.model != TensionModel::Rigid;
    if opts.cable_columns && !elastic {
        warnings.push(
            "--columns cable: the cable model is rigid, so there are no commanded lengths, elongations or stiffnesses; the columns are left out".into(),
        );
    }
    let columns = csv::Columns {
        cable: opts.cable_columns && elastic,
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
    let summary_out = opts
        .summary
        .as_ref()
        .map(|p| Output::create(p))
        .transpose()?;
    let out_name = out.name();
    let io_err = |e: std::io::Error| Error::io("cannot write output", Path::new(&out_name), e);
    let header = csv::header(n, columns);
    out.write_all(header.as_bytes()).map_err(io_err)?;
    let analysis = Analysis::new(&config).with_geometric_stiffness(opts.geometric_stiffness);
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
    progress.finish();
    out.commit()?;
    if let (Some(shard), Some(mout)) = (opts.shard, meta_out) {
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
        write_json_to(mout, &sidecar_path(&opts.output), &meta)?;
    }
    if let (Some(path), Some(sout)) = (&opts.summary, summary_out) {
        write_json_to(sout, path, &summary)?;
    }
    Ok((summary, warnings))
}

/// A rayon pool of `threads` workers (all cores when `None`).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(Error::Usage("--threads must be at least 1".into()));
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
