//! `analyze CONFIG --certify DEPTH -o boxes.csv`: the box map of a config's grid
//! extent ([`super::certify`]), written through a temporary file and renamed, with its
//! summary and the grid's point estimate for comparison.

use super::{certify, Certifier, Leaf, Region, Verdict, Volumes, MAX_DEPTH};
use crate::commands::{thread_pool, ConfigSource};
use crate::error::{ConfigError, ConfigIssue, Error, Result};
use crate::export::{check_distinct, commit_all, write_json_into, Output, RunPath};
use crate::workspace::{Analysis, PointStatus};
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The columns of a box map: the box, its label and bisection depth, and for `out`
/// the facet that proves it and by how much.
pub const HEADER: &str = "xmin,xmax,ymin,ymax,zmin,zmax,status,depth,cause,excess\n";

/// Options of `analyze --certify`.
#[derive(Debug, Clone)]
pub struct CertifyOptions {
    /// Where the config comes from.
    pub source: ConfigSource,
    /// The box map CSV (`-` for standard output).
    pub output: PathBuf,
    /// Also write the summary as JSON here.
    pub summary: Option<PathBuf>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Bisection levels below the grid's extent.
    pub depth: u32,
}

/// The summary of a box map.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CertifySummary {
    /// The depth asked for.
    pub depth: u32,
    /// Leaf boxes written.
    pub boxes: usize,
    /// Leaves by label.
    pub boxes_in: usize,
    /// Leaves proved infeasible.
    pub boxes_out: usize,
    /// Leaves not decided.
    pub boxes_undecided: usize,
    /// Boxes labelled over every level (the work done).
    pub boxes_checked: u64,
    /// The volumes (m^3; m^2 or m for a flat extent).
    pub volumes: Volumes,
    /// The grid's points.
    pub grid_points: u64,
    /// The grid's feasible points.
    pub grid_feasible: u64,
    /// The grid's estimate of the feasible volume: feasible points times the voxel,
    /// as `analyze` reports it.
    pub grid_volume: f64,
    /// The grid's feasible points that lie in an `out` box (none if both are right).
    pub grid_feasible_in_out: u64,
    /// The grid's points not feasible that lie in an `in` box (none if both are right).
    pub grid_infeasible_in_in: u64,
    /// Seconds spent certifying.
    pub certify_seconds: f64,
    /// Seconds spent on the grid's points.
    pub grid_seconds: f64,
    /// Worker threads.
    pub threads: usize,
}

impl CertifySummary {
    /// The one-line summary printed on stderr.
    pub fn line(&self) -> String {
        let v = &self.volumes;
        format!(
            "{} boxes at depth <= {}: certified inner volume {:.6} m^3, outer bound {:.6} m^3, undecided {:.2} % of {:.6} m^3; grid estimate {:.6} m^3 ({} of {} points feasible); {:.2} s certifying, {:.2} s on the grid",
            self.boxes,
            self.depth,
            v.inner,
            v.outer,
            100.0 * v.undecided_share,
            v.total,
            self.grid_volume,
            self.grid_feasible,
            self.grid_points,
            self.certify_seconds,
            self.grid_seconds
        )
    }
}

/// The grid's extent as a box: from its first to its last point on each axis.
pub fn extent(grid: &crate::grid::Grid) -> Region {
    let hi = |a: usize| grid.coordinate(a, grid.counts[a] - 1);
    Region {
        lo: grid.lo,
        hi: [hi(0), hi(1), hi(2)],
    }
}

/// One row of a box map.
pub fn format_leaf(out: &mut String, leaf: &Leaf, case_names: &[String], cable_names: &[String]) {
    use std::fmt::Write;
    let r = &leaf.region;
    let _ = write!(
        out,
        "{},{},{},{},{},{},{},{}",
        r.lo[0],
        r.hi[0],
        r.lo[1],
        r.hi[1],
        r.lo[2],
        r.hi[2],
        leaf.verdict.name(),
        leaf.depth
    );
    match &leaf.verdict {
        Verdict::Out(s) => {
            let names: Vec<&str> = s.cables.iter().map(|&i| cable_names[i].as_str()).collect();
            let _ = writeln!(
                out,
                ",{} {}({}),{:.6e}",
                case_names[s.case],
                if s.positive { '+' } else { '-' },
                names.join(" "),
                s.excess
            );
        }
        _ => out.push_str(",,\n"),
    }
}

/// The leaf holding `p` among `leaves` (the first, for a point on a shared face);
/// `None` outside them all. NB: a linear scan per point is too slow for a large grid;
/// [`grid_check`] walks the leaves instead.
fn contains(r: &Region, p: &[f64; 3]) -> bool {
    (0..3).all(|a| r.lo[a] <= p[a] && p[a] <= r.hi[a])
}

/// The grid's verdicts against the box map: how many feasible points lie in `out`
/// boxes and how many points not feasible in `in` boxes.
fn grid_check(grid: &crate::grid::Grid, leaves: &[Leaf], feasible: &[bool]) -> (u64, u64) {
    let index_range = |a: usize, lo: f64, hi: f64| {
        let n = grid.counts[a];
        let first = (0..n).find(|&k| grid.coordinate(a, k) >= lo).unwrap_or(n);
        let last = (0..n).rev().find(|&k| grid.coordinate(a, k) <= hi);
        (first, last)
    };
    let mut bad_out = 0;
    let mut bad_in = 0;
    for leaf in leaves {
        let want = match leaf.verdict {
            Verdict::In => true,
            Verdict::Out(_) => false,
            Verdict::Undecided => continue,
        };
        let r = &leaf.region;
        let ranges: Vec<(u64, Option<u64>)> =
            (0..3).map(|a| index_range(a, r.lo[a], r.hi[a])).collect();
        let (Some(lx), Some(ly), Some(lz)) = (ranges[0].1, ranges[1].1, ranges[2].1) else {
            continue;
        };
        for k in ranges[2].0..=lz {
            for j in ranges[1].0..=ly {
                for i in ranges[0].0..=lx {
                    let idx = i + grid.counts[0] * (j + grid.counts[1] * k);
                    let p = grid.point(idx);
                    if !contains(r, &p) {
                        continue;
                    }
                    match (want, feasible[idx as usize]) {
                        (true, false) => bad_in += 1,
                        (false, true) => bad_out += 1,
                        _ => {}
                    }
                }
            }
        }
    }
    (bad_out, bad_in)
}

/// Runs the certification: the box map and summary are committed together at the end,
/// or neither. `progress` is called with the levels done and the levels asked for.
pub fn run(opts: &CertifyOptions, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<CertifySummary> {
    let mut paths = vec![
        RunPath::input("CONFIG", &opts.source.path),
        RunPath::output("output", &opts.output),
    ];
    if let Some(p) = &opts.summary {
        paths.push(RunPath::output("summary", p));
    }
    check_distinct(&paths)?;
    if opts.depth > MAX_DEPTH {
        return Err(Error::option(
            "certify",
            opts.depth,
            format!("the depth must be in 0..={MAX_DEPTH}"),
        ));
    }
    let config = opts.source.load()?;
    let grid = config.grid.clone().ok_or_else(|| {
        Error::Config(ConfigError {
            file: opts.source.path.display().to_string(),
            issues: vec![ConfigIssue::new(
                "grid",
                None,
                "analyze --certify needs a [grid] table with x, y, z and step: its extent is the box certified".to_string(),
            )],
        })
    })?;
    let certifier = Certifier::new(&config)?;
    let pool = thread_pool(opts.threads)?;
    let mut out = Output::create(&opts.output)?;
    let mut summary_out = opts
        .summary
        .as_ref()
        .map(|p| Output::create(p))
        .transpose()?;
    let root = extent(&grid);
    let start = std::time::Instant::now();
    let checked = std::sync::atomic::AtomicU64::new(0);
    let leaves = pool.install(|| {
        certify(&certifier, root, opts.depth, &|d, done| {
            checked.store(done, std::sync::atomic::Ordering::Relaxed);
            progress(u64::from(d) + 1, u64::from(opts.depth) + 1);
        })
    })?;
    let certify_seconds = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let analysis = Analysis::new(&config).with_verdict_only(true);
    let feasible: Vec<bool> = pool.install(|| {
        (0..grid.len())
            .into_par_iter()
            .map_init(
                || analysis.evaluator(),
                |ev, i| ev.evaluate(grid.point(i)).status == PointStatus::Feasible,
            )
            .collect()
    });
    let grid_seconds = start.elapsed().as_secs_f64();
    let (grid_feasible_in_out, grid_infeasible_in_in) = grid_check(&grid, &leaves, &feasible);
    let case_names: Vec<String> = config.load_cases.iter().map(|c| c.name.clone()).collect();
    let cable_names: Vec<String> = config.routes.iter().map(|r| r.name.clone()).collect();
    let name = out.name();
    let io_err = |e: std::io::Error| Error::io("cannot write output", Path::new(&name), e);
    let mut text = String::from(HEADER);
    for leaf in &leaves {
        format_leaf(&mut text, leaf, &case_names, &cable_names);
        if text.len() > 1 << 20 {
            out.write_all(text.as_bytes()).map_err(io_err)?;
            text.clear();
        }
    }
    out.write_all(text.as_bytes()).map_err(io_err)?;
    let count = |f: fn(&Verdict) -> bool| leaves.iter().filter(|l| f(&l.verdict)).count();
    let axes: Vec<usize> = (0..3).filter(|&a| grid.counts[a] > 1).collect();
    let voxel: f64 = axes.iter().map(|&a| grid.step[a]).product();
    let grid_feasible = feasible.iter().filter(|&&f| f).count() as u64;
    let summary = CertifySummary {
        depth: opts.depth,
        boxes: leaves.len(),
        boxes_in: count(|v| *v == Verdict::In),
        boxes_out: count(|v| matches!(v, Verdict::Out(_))),
        boxes_undecided: count(|v| *v == Verdict::Undecided),
        boxes_checked: checked.load(std::sync::atomic::Ordering::Relaxed),
        volumes: Volumes::of(&leaves, &root),
        grid_points: grid.len(),
        grid_feasible,
        grid_volume: grid_feasible as f64 * voxel,
        grid_feasible_in_out,
        grid_infeasible_in_in,
        certify_seconds,
        grid_seconds,
        threads: pool.current_num_threads(),
    };
    let mut outputs = vec![out];
    if let (Some(path), Some(sout)) = (&opts.summary, summary_out.as_mut()) {
        write_json_into(sout, path, &summary)?;
    }
    outputs.extend(summary_out);
    commit_all(outputs)?;
    Ok(summary)
}
