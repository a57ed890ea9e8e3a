//! `cdpr-wfw analyze`: the wrench-feasible voxel map of a config's grid, as CSV.

use super::plot::{standard_set_paths, StandardSet};
use super::ConfigSource;
use crate::cable::TensionModel;
use crate::error::{ConfigError, ConfigIssue, Error, Result};
use crate::export::meta::{fnv1a64, sidecar_path, RunMeta};
use crate::export::{check_distinct, commit_all, csv, write_json_into, Output, RunPath};
use crate::uncertainty::{Method, Uncertainty, UncertaintyOptions};
use crate::workspace::{
    fine_grid, refine, run_points, RowsChecksum, Shard, MAX_GRID_POINTS, MAX_REFINE_LEVELS,
};
use crate::workspace::{Analysis, Robustness, Summary};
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
    /// Add the `largest_tilt` column: each feasible position's largest tilt about this
    /// axis.
    pub largest_tilt: Option<crate::workspace::TiltAxis>,
    /// Add the interference column: the smallest distance between cables.
    pub interference_columns: bool,
    /// Which points: the whole grid, a shard of it, or a refinement of its boundary.
    pub extent: Extent,
    /// Also draw the standard set of pictures into this directory (see
    /// [`super::standard_set`]); they are committed with the CSV.
    pub plot: Option<PathBuf>,
    /// Carry a fit's uncertainty to every point ([`crate::uncertainty`]).
    pub uncertainty: Option<UncertaintyOptions>,
}

/// Which points `analyze` evaluates and writes. NB: one enum, so that a shard of a
/// refinement (which depends on the whole grid) cannot be asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extent {
    /// Every point of the grid, in grid order.
    #[default]
    Grid,
    /// Only this part of the grid, with a sidecar (`OUT.meta.json`) for `merge`; needs
    /// the output in a file.
    Shard(Shard),
    /// The grid and, this many levels down (`step / 2^levels`), the points of every cell
    /// whose corners disagree.
    Refine(u32),
}

impl Extent {
    /// The shard, if this is one.
    pub fn shard(self) -> Option<Shard> {
        match self {
            Extent::Shard(s) => Some(s),
            _ => None,
        }
    }
}

/// What `analyze` did.
#[derive(Debug)]
pub struct AnalyzeOutcome {
    /// The run's summary.
    pub summary: Summary,
    /// Warnings to show the user.
    pub warnings: Vec<String>,
    /// The cable columns were asked for but the cable model is rigid, so they were
    /// left out.
    pub cable_columns_dropped: bool,
    /// Warnings about the standard pictures (planes the grid does not have).
    pub picture_warnings: Vec<String>,
    /// The pictures written by `plot`.
    pub pictures: Vec<PathBuf>,
}

/// The most worker threads a run accepts. NB: threads beyond the cores only cost:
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
    if let Some(axis) = opts.largest_tilt {
        text.push_str(&format!("# largest_tilt={}\n", axis.name()));
    }
    // NB: only when asked, so that the hash of every other run stays what it was.
    if opts.interference_columns {
        text.push_str("# columns interference=true\n");
    }
    // NB: only when asked for, so that the hash of every other run stays as it was.
    if opts.margin_columns {
        text.push_str("# columns margin=true\n");
    }
    if let Some(u) = &opts.uncertainty {
        let report = std::fs::read_to_string(&u.report).unwrap_or_default();
        text.push_str(&u.hash_text(&report));
    }
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// The paths `analyze` reads and writes, for [`check_distinct`].
fn run_paths(opts: &AnalyzeOptions) -> Vec<RunPath> {
    let mut paths = vec![
        RunPath::input("CONFIG", &opts.source.path),
        RunPath::output("output", &opts.output),
    ];
    if opts.extent.shard().is_some() {
        paths.push(RunPath::sidecar_of("output", &sidecar_path(&opts.output)));
    }
    if let Some(p) = &opts.summary {
        paths.push(RunPath::output("summary", p));
    }
    if let Some(u) = &opts.uncertainty {
        paths.push(RunPath::input("uncertainty", &u.report));
    }
    if let Some(dir) = &opts.plot {
        for p in standard_set_paths(&opts.output, dir) {
            paths.push(RunPath::output("plot", &p));
        }
    }
    paths
}

/// The `[grid]` table a command needs, or the config error saying it is missing (the
/// same for every command).
pub(crate) fn required_grid(
    config: &crate::Config,
    file: &Path,
    command: &str,
) -> Result<crate::grid::Grid> {
    config.grid.clone().ok_or_else(|| {
        Error::Config(ConfigError {
            file: file.display().to_string(),
            issues: vec![ConfigIssue::new(
                "grid",
                None,
                format!("{command} needs a [grid] table with x, y, z and step"),
            )],
        })
    })
}

/// Why `--columns margin` is refused under the catenary with a weight.
pub const MARGIN_UNDER_CATENARY: &str = "--columns margin is not available under the catenary with a weight (cable.weight_per_length > 0): the capacity margin is a property of one structure matrix, while a sagging cable's pull turns with its tension, so the straight cables' margin would not be this robot's (use a straight cable model, or weight_per_length = 0)";

/// Runs the analysis: every output is opened before the work and all are committed
/// together at its end, or none. `progress` is called with the number of points
/// written so far and the number to write, from the thread that writes them.
pub fn analyze(
    opts: &AnalyzeOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<AnalyzeOutcome> {
    check_distinct(&run_paths(opts))?;
    // NB: the binary refuses these combinations before any work; a library caller
    // gets the same typed error.
    if opts.output == Path::new("-") {
        if opts.plot.is_some() {
            return Err(needs_file("plot"));
        }
        if opts.extent.shard().is_some() {
            return Err(needs_file("shard"));
        }
    }
    let config = opts.source.load()?;
    if let Some(why) = crate::workspace::catenary::unsupported(&config) {
        return Err(Error::Mismatch(why));
    }
    if opts.margin_columns && crate::workspace::catenary::catenary_of(&config).is_some() {
        return Err(Error::Mismatch(MARGIN_UNDER_CATENARY.into()));
    }
    let mut warnings = config.warnings.clone();
    let grid = required_grid(&config, &opts.source.path, "analyze")?;
    let n = config.cable_count();
    warnings.extend(cable_count_message(&config));
    if let Some(statics) = crate::underactuated::Statics::new(&config) {
        return analyze_underactuated(opts, &config, &grid, &statics, warnings);
    }
    warnings.extend(singular_design_message(&config, &grid));
    let elastic = config.cable.model != TensionModel::Rigid;
    let columns = csv::Columns {
        cable: opts.cable_columns && elastic,
        catenary: opts.cable_columns && config.cable.model == TensionModel::Catenary,
        orientations: config.orientation_set.as_ref().map(|s| s.require),
        largest_tilt: opts.largest_tilt.is_some(),
        interference: opts.interference_columns,
        margin: opts.margin_columns,
        closure: config.condition == crate::config::Condition::WrenchClosure,
        sampled: opts
            .uncertainty
            .as_ref()
            .is_some_and(|u| u.method == Method::Sampled),
        linear: opts
            .uncertainty
            .as_ref()
            .is_some_and(|u| u.method == Method::Linear),
    };
    let uncertainty = match &opts.uncertainty {
        Some(u) => {
            u.validate()?;
            if matches!(opts.extent, Extent::Refine(_)) {
                return Err(Error::Combination {
                    option: "uncertainty",
                    other: "refine",
                    reason: "the robust workspace is counted on the grid's voxels; a refinement's cells have other sizes".into(),
                });
            }
            if u.method == Method::Linear && config.orientation_set.is_some() {
                return Err(Error::Mismatch(
                    "the linear uncertainty method differentiates the margin at the fixed platform.orientation; it cannot be combined with a config's [orientation_set] (use --uncertainty-method sampled)".into(),
                ));
            }
            let unc = Uncertainty::read(&u.report, &config)?;
            if unc.targets.is_empty() {
                warnings.push(format!(
                    "{}: none of the report's parameters moves the analysed geometry (pulley points, radii, anchors): every draw is the nominal robot",
                    unc.file
                ));
            }
            Some((unc, u))
        }
        None => None,
    };
    let perturbed: Vec<crate::Config> = match &uncertainty {
        None => Vec::new(),
        Some((unc, u)) => match u.method {
            Method::Sampled => unc.draws(&config, u.samples, u.seed)?,
            Method::Linear => {
                let mut v = Vec::new();
                for (s, dir) in unc.principal() {
                    for sign in [1.0, -1.0] {
                        let delta = dir.clone() * (sign * s);
                        v.push(unc.apply(&config, delta.as_slice()).ok_or_else(|| {
                            Error::data(
                                &unc.file,
                                None,
                                Some("covariance"),
                                "one sigma along a principal direction of the covariance makes a pulley radius negative",
                                "a radius uncertainty small against the radius, or --uncertainty-method sampled",
                            )
                        })?);
                    }
                }
                v
            }
        },
    };
    let robustness = uncertainty
        .as_ref()
        .map(|(_, u)| Robustness::new(u.method, &perturbed, u.confidence, u.k));
    if opts.largest_tilt.is_some() && config.orientation_set.is_some() {
        return Err(Error::Mismatch(
            "the largest tilt is measured from the fixed platform.orientation; it cannot be combined with a config's [orientation_set]".into(),
        ));
    }
    if opts.margin_columns || columns.linear {
        let evaluations = grid.len() as f64
            * config.orientation_set.as_ref().map_or(1, |s| s.len()) as f64
            * (1 + perturbed.len()) as f64;
        warnings.extend(margin_cost(&config, evaluations)?);
    }
    let pool = thread_pool(opts.threads)?;
    if let Extent::Refine(levels) = opts.extent {
        if !(1..=MAX_REFINE_LEVELS).contains(&levels) {
            return Err(Error::option(
                "refine",
                levels,
                format!("must be in 1..={MAX_REFINE_LEVELS}"),
            ));
        }
        let fine = fine_grid(&grid, levels);
        if fine.len() > MAX_GRID_POINTS.saturating_mul(1000) {
            return Err(Error::option(
                "refine",
                levels,
                format!("the finest lattice would have {} points", fine.len()),
            ));
        }
    }
    let shard = opts.extent.shard();
    let indices = shard.map_or(0..grid.len(), |s| s.range(grid.len()));
    let mut out = Output::create(&opts.output)?;
    let meta_out = match shard {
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
                return Err(Error::Combination {
                    option: "plot",
                    other: "output",
                    reason: format!(
                        "the voxel map must be in a regular file to draw it from; {} is not one",
                        opts.output.display()
                    ),
                });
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
        .with_largest_tilt(opts.largest_tilt)
        .with_cable_distance(opts.interference_columns)
        .with_margin(opts.margin_columns || columns.linear)
        .with_robustness(robustness.as_ref())
        // NB: without the cable columns only the summary's stiffness extremes are
        // written: points that cannot reach them are not decomposed.
        .with_point_stiffness(columns.cable);
    let writer = csv::CsvWriter::new(columns);
    let start = std::time::Instant::now();
    let refined = match opts.extent {
        Extent::Refine(levels) => Some(pool.install(|| refine(&analysis, &grid, levels))),
        _ => None,
    };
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
    let mut written = 0u64;
    let mut checksum = RowsChecksum::default();
    let mut summary = pool.install(|| {
        run_points(
            &analysis,
            count,
            &point_of,
            |block| writer.format_block(block, &config),
            |records, text| {
                written += records.len() as u64;
                progress(written, count);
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
    if let (Some(s), Some((unc, u))) = (summary.uncertainty.as_mut(), &uncertainty) {
        s.seed = (u.method == Method::Sampled).then_some(u.seed);
        s.parameters = unc.names.clone();
        s.held = unc.held.clone();
    }
    summary.set_volume(&grid);
    let mut drawn = Vec::new();
    let mut picture_warnings = Vec::new();
    let mut created_dir = None;
    if let Some(set) = pictures {
        let staged = out.staged_path()?.ok_or_else(|| {
            Error::Internal("the voxel map is not staged in a file to draw from".into())
        })?;
        let (pics, plot_warnings, dir) = set.draw(&staged)?;
        picture_warnings = plot_warnings;
        drawn = pics;
        created_dir = Some(dir);
    }
    let mut outputs = vec![out];
    if let (Some(shard), Some(mut mout)) = (shard, meta_out) {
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
        cable_columns_dropped: opts.cable_columns && !elastic,
        picture_warnings,
        pictures,
    })
}

/// The analysis of a robot of fewer than 6 cables (docs/model.md 11): the equilibrium at
/// every grid position, as CSV ([`crate::underactuated::header`]).
fn analyze_underactuated(
    opts: &AnalyzeOptions,
    config: &crate::Config,
    grid: &crate::grid::Grid,
    statics: &crate::underactuated::Statics<'_>,
    mut warnings: Vec<String>,
) -> Result<AnalyzeOutcome> {
    let refuse = |option: &str, why: &str| {
        Err(Error::Mismatch(format!(
            "{option} is not available for the under-actuated analysis of a robot of {} cables (the equilibrium map): {why}",
            config.cable_count()
        )))
    };
    // NB: each refusal says why, so that the user knows whether to wait or to ask otherwise.
    const NOT_YET: &str = "not implemented for the equilibrium map yet; run the whole grid";
    const SETTLES: &str =
        "the platform's orientation is not commanded, it settles where the weight is balanced (columns roll, pitch, yaw)";
    match opts.extent {
        Extent::Grid => {}
        Extent::Shard(_) => return refuse("--shard", NOT_YET),
        Extent::Refine(_) => return refuse("--refine", NOT_YET),
    }
    if opts.plot.is_some() {
        return refuse(
            "--plot",
            "draw the map with `plot MAP.csv` instead (any column, e.g. --color pitch)",
        );
    }
    if opts.margin_columns {
        return refuse(
            "--columns margin",
            "fewer cables than the platform has coordinates span no full wrench set, so there is no capacity margin",
        );
    }
    if opts.cable_columns {
        return refuse(
            "--columns cable",
            "the map already has the lengths l1..lN that command each equilibrium",
        );
    }
    if opts.largest_tilt.is_some() {
        return refuse("--largest-tilt", SETTLES);
    }
    if opts.interference_columns {
        return refuse(
            "--columns interference",
            "interference is checked at the pose reached and written as status `interference`; the distance column is not computed there yet",
        );
    }
    if opts.uncertainty.is_some() {
        return refuse("--uncertainty", NOT_YET);
    }
    if config.orientation_set.is_some() {
        return refuse("an [orientation_set]", SETTLES);
    }
    if config.condition == crate::config::Condition::WrenchClosure {
        return refuse(
            "[analysis] condition = \"wrench_closure\"",
            "wrench closure needs more cables than coordinates; an under-actuated robot is never wrench-closed",
        );
    }
    warnings.extend(underactuated_warnings(config));
    let pool = thread_pool(opts.threads)?;
    let mut out = Output::create(&opts.output)?;
    let mut summary_out = opts
        .summary
        .as_ref()
        .map(|p| Output::create(p))
        .transpose()?;
    let out_name = out.name();
    let io_err = |e: std::io::Error| Error::io("cannot write output", Path::new(&out_name), e);
    let start = std::time::Instant::now();
    let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
    let equilibria = pool.install(|| crate::underactuated::solve_all(statics, &points));
    let mut text = crate::underactuated::header(config.cable_count());
    for e in &equilibria {
        crate::underactuated::format_row(&mut text, e);
    }
    out.write_all(text.as_bytes()).map_err(io_err)?;
    let mut summary = crate::underactuated::summarise(
        &equilibria,
        config,
        start.elapsed().as_secs_f64(),
        pool.current_num_threads(),
    );
    summary.set_volume(grid);
    let mut outputs = vec![out];
    if let (Some(path), Some(sout)) = (&opts.summary, summary_out.as_mut()) {
        write_json_into(sout, path, &summary)?;
    }
    outputs.extend(summary_out);
    commit_all(outputs)?;
    Ok(AnalyzeOutcome {
        summary,
        warnings,
        cable_columns_dropped: false,
        picture_warnings: Vec::new(),
        pictures: Vec::new(),
    })
}

/// The most facet candidates the capacity margin may enumerate per point.
pub const MAX_MARGIN_FACETS: f64 = 5.0e6;

/// Seconds one facet candidate of the margin costs on one core (measured: 100 cables,
/// C(100, 5) = 7.5e7 candidates, 12 s per point).
const SECONDS_PER_FACET: f64 = 1.6e-7;

/// The cost of the capacity margin at `evaluations` points (grid points times
/// orientations times perturbed robots): its facet candidates grow as `C(m, k - 1)` for
/// `m` cables and `k` balanced rows, so a large robot is refused before the work when
/// one point would need more than [`MAX_MARGIN_FACETS`], and a run estimated at more
/// than a minute is announced.
fn margin_cost(config: &crate::Config, evaluations: f64) -> Result<Option<String>> {
    let m = config.cable_count();
    let k = config.motion.rows().len();
    let facets = binomial(m, k.saturating_sub(1));
    let per_point = facets * SECONDS_PER_FACET;
    if facets > MAX_MARGIN_FACETS {
        return Err(Error::option(
            "columns",
            "margin",
            format!(
                "the capacity margin of {m} cables in {k} rows enumerates C({m}, {}) = {facets:.3e} facet candidates per point (about {per_point:.0} s per point on one core); at most {MAX_MARGIN_FACETS:.0e} are allowed: analyse a robot of fewer cables, or leave out the margin",
                k - 1
            ),
        ));
    }
    let total = per_point * evaluations;
    Ok((total > 60.0).then(|| {
        format!(
            "the capacity margin of {m} cables enumerates {facets:.3e} facet candidates per point: about {total:.0} s of one core for {evaluations:.0} evaluations"
        )
    }))
}

/// `C(n, k)` as a float (exact for the sizes that matter here).
fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// What the under-actuated analysis of `config` leaves out, to tell the user: load
/// cases other than the weight at rest, and a catenary's sag.
pub fn underactuated_warnings(config: &crate::Config) -> Vec<String> {
    let mut warnings = Vec::new();
    let default_static = config.load_cases.len() == 1
        && config.load_cases[0]
            == crate::wrench::LoadCase::acceleration("static", Default::default());
    if !default_static {
        warnings.push(format!(
            "the under-actuated analysis balances the platform's weight at rest; the config's {} load case(s) are not used",
            config.load_cases.len()
        ));
    }
    if config.cable.model == TensionModel::Catenary {
        warnings.push(
            "the under-actuated analysis takes the cables straight: the catenary's sag is not applied to the equilibrium (its lengths are the linear law's)".into(),
        );
    }
    warnings
}

/// `option` writes a file beside the voxel map, which standard output is not.
fn needs_file(option: &'static str) -> Error {
    Error::Combination {
        option,
        other: "output",
        reason: "the voxel map must be in a file".into(),
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// What to tell the user about a robot of fewer than 7 cables, if anything. With every
/// anchor at the centre of mass the platform is a point mass: the moment rows of the structure
/// matrix vanish and the map is the translational workspace, which is meaningful. A
/// rigid body of 3 to 5 cables, or a point mass of 3, is under-actuated (docs/model.md 11): the
/// run is the equilibrium map instead, and the message says so. Otherwise fewer than 7
/// cables cannot resist every wrench (docs/model.md 5), and the message says what to do.
pub fn cable_count_message(config: &crate::Config) -> Option<String> {
    use crate::underactuated::Kind;
    let n = config.cable_count();
    match Kind::of(config) {
        Some(Kind::RigidBody { .. }) => {
            let kind = Kind::of(config)?;
            return Some(format!(
                "{n} cables: the platform is under-actuated (a rigid body needs at least 6 cables to hold its 6 coordinates), so the run is its equilibrium map (docs/model.md 11): at each position the commanded coordinates ({}) are held and {} settle where the weight is balanced; the columns give the orientation reached, the tensions, the cable lengths that command it and whether it is stable",
                commanded(n),
                kind.free_angles().join(", ")
            ));
        }
        Some(Kind::PointMass) => {
            return Some(format!(
                "{n} cables holding a point mass: the run is its equilibrium map (docs/model.md 11): the tensions balancing the weight at each position (a 3 x 3 system), the cable lengths that command it, and whether they are within the limits"
            ));
        }
        None => {}
    }
    let rows = config.motion.rows().len();
    if rows < 6 {
        // NB: a motion pattern says which rows are balanced; r rows need r + 1 cables.
        return (n <= rows).then(|| {
            format!(
                "{n} cables for motion \"{}\", which balances {rows} wrench components: at least {} cables are needed for a wrench-feasible workspace, so few or no points will be feasible",
                config.motion.name(),
                rows + 1
            )
        });
    }
    if n >= 7 {
        return None;
    }
    Some(if crate::underactuated::is_point_mass(config) {
        format!(
            "{n} cables with one common anchor point: the platform is a point mass (moments vanish), so the map is its translational workspace"
        )
    } else {
        format!(
            "{n} cables: a rigid platform (6 DOF) is not fully constrained (wrench closure needs at least 7 cables), so a point is wrench-feasible only where the load cases keep every cable taut (gravity does, for a suspended robot); \
             for a crane, analyse the platform as a point mass (`[platform] motion = \"3T\"`, or every anchor at the centre of mass)"
        )
    })
}

/// The coordinates an under-actuated robot of `n` cables commands.
fn commanded(n: usize) -> &'static str {
    match n {
        3 => "x, y, z",
        4 => "x, y, z and the yaw",
        _ => "x, y, z, the yaw and the pitch",
    }
}

/// A rayon pool of `threads` workers (all cores when `None`).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    match threads {
        Some(0) => return Err(Error::option("threads", 0, "must be at least 1")),
        Some(t) if t > MAX_THREADS => {
            return Err(Error::option(
                "threads",
                t,
                format!("at most {MAX_THREADS} worker threads (the default is one per core)"),
            ))
        }
        _ => {}
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Internal(format!("cannot start worker threads: {e}")))
}

/// A warning when the structure matrix, at the platform orientation and restricted to
/// the motion pattern's rows, is rank-deficient at every valid pose of a 3 x 3 x 3
/// sample of the grid (its corners, edge midpoints and centre): a design whose cables
/// cannot make some wrench anywhere, e.g. no moment about z when every cable's line
/// crosses the vertical through the centre. Every point then needs the clarabel
/// fallback, and the feasible set does not survive a small change of the geometry.
fn singular_design_message(config: &crate::Config, grid: &crate::grid::Grid) -> Option<String> {
    use crate::kinematics::{structure_matrix_only, structure_rank, Pose};
    // NB: a point mass as 6D has no moments to make; cable_count_message says so.
    if crate::underactuated::is_point_mass(config) {
        return None;
    }
    let rows = config.motion.rows();
    let mut w = nalgebra::DMatrix::zeros(6, config.cable_count());
    let mut sampled = 0;
    let mut largest_rank = 0;
    let pick = |axis: usize, k: u64| grid.coordinate(axis, k * (grid.counts[axis] - 1) / 2);
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                let pose = Pose {
                    position: [pick(0, i), pick(1, j), pick(2, k)].into(),
                    rotation: config.orientation,
                };
                if structure_matrix_only(&config.routes, &pose, &mut w).is_err() {
                    continue;
                }
                sampled += 1;
                largest_rank = largest_rank.max(structure_rank(&w, rows));
            }
        }
    }
    (sampled > 0 && largest_rank < rows.len()).then(|| {
        format!(
            "the structure matrix has rank {largest_rank}, below the {} wrench components of motion \"{}\", at every one of the {sampled} valid poses sampled over the grid: the cables cannot make every wrench there (some component is a combination of the others), so each point goes through the clarabel fallback and its verdict does not survive a small change of the geometry; check the pulley points and anchors, or choose the motion pattern the robot has",
            rows.len(),
            config.motion.name()
        )
    })
}
