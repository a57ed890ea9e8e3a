//! The ordered parallel driver (docs/model.md 8): points are evaluated in parallel and
//! handed on in grid order (x fastest, then y, then z), chunk by chunk, so memory does
//! not grow with the grid and output does not depend on the thread count.

use super::point::{Analysis, PointRecord, StiffnessBound};
use super::summary::Summary;
use crate::error::{Error, Result};
use crate::grid::Grid;
use rayon::prelude::*;
use std::time::Instant;

/// Points per chunk: evaluated in parallel, then handed on in order.
pub const CHUNK: usize = 16384;

/// Evaluates `indices` of `grid` in parallel and hands the records to `sink` in order,
/// chunk by chunk, on a separate thread so that evaluation and output overlap. Runs
/// in the current rayon pool.
pub fn run_grid<F>(
    analysis: &Analysis<'_>,
    grid: &Grid,
    indices: std::ops::Range<u64>,
    mut sink: F,
) -> Result<Summary>
where
    F: FnMut(&[PointRecord]) -> Result<()> + Send,
{
    let start = indices.start;
    run_points(
        analysis,
        indices.end - start,
        |i| grid.point(start + i),
        |_| String::new(),
        |records, _| sink(records),
    )
}

/// Evaluates the points `point_of(0..count)` in parallel and hands them to `sink` in
/// that order, chunk by chunk, on a separate thread (see [`run_grid`]). `format` turns
/// blocks of records into output text in parallel, in the pool, before they reach the
/// sink: the writer thread only writes, and never waits for the pool (which would
/// deadlock a one-thread pool whose thread is waiting for the writer).
pub fn run_points<P, T, F>(
    analysis: &Analysis<'_>,
    count: u64,
    point_of: P,
    format: T,
    mut sink: F,
) -> Result<Summary>
where
    P: Fn(u64) -> [f64; 3] + Sync,
    T: Fn(&[PointRecord]) -> String + Sync,
    F: FnMut(&[PointRecord], &[String]) -> Result<()> + Send,
{
    let start = Instant::now();
    let mut summary = Summary::start(analysis);
    // NB: the run's stiffness extremes so far; only the work done depends on when
    // which thread offers what, never a record the summary uses.
    let bound = StiffnessBound::default();
    let bound = &bound;
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<PointRecord>, Vec<String>)>(2);
        let summary = &mut summary;
        let writer = scope.spawn(move || -> Result<()> {
            for (chunk, text) in rx {
                for rec in &chunk {
                    summary.add(rec, analysis);
                }
                sink(&chunk, &text)?;
            }
            Ok(())
        });
        let mut first = 0;
        while first < count {
            let last = (first + CHUNK as u64).min(count);
            // NB: leaves of at most MAX_LEAF points, so that the wait at the chunk's end
            // for the last leaf stays short.
            let records: Vec<PointRecord> = (0..(last - first) as usize)
                .into_par_iter()
                .with_max_len(MAX_LEAF)
                .map_init(
                    || analysis.evaluator_with_bound(Some(bound)),
                    |ev, k| {
                        let rec = ev.evaluate(point_of(first + k as u64));
                        bound.offer(&rec);
                        rec
                    },
                )
                .collect();
            let text: Vec<String> = records.par_chunks(FORMAT_BLOCK).map(&format).collect();
            if tx.send((records, text)).is_err() {
                break; // the writer failed; its error is returned below
            }
            first = last;
        }
        drop(tx);
        writer
            .join()
            .map_err(|_| Error::Internal("output thread panicked".into()))?
    })?;
    summary.finish(start.elapsed().as_secs_f64());
    Ok(summary)
}

/// Largest number of points one parallel task evaluates.
const MAX_LEAF: usize = 512;

/// Records per block of output text formatted by one task.
pub const FORMAT_BLOCK: usize = 1024;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::workspace::PointStatus;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// More points than a chunk, so that chunks are handed on one after the other.
    #[test]
    fn records_come_in_order_and_do_not_depend_on_the_thread_count() {
        // A weak cable, so that the grid holds feasible and infeasible points.
        let sets = ["cable.tension_max=15".to_string()];
        let config = Config::load("configs/minimal.toml".as_ref(), &sets).unwrap();
        let analysis = Analysis::new(&config);
        let grid = config.grid.clone().unwrap();
        let count = CHUNK as u64 + 2 * grid.len() + 5;
        let point_of = |i: u64| grid.point(i % grid.len());
        let mut ev = analysis.evaluator();
        let serial: Vec<PointRecord> = (0..count).map(|i| ev.evaluate(point_of(i))).collect();
        assert!(serial.iter().any(|r| r.status == PointStatus::Feasible));
        assert!(serial.iter().any(|r| r.status != PointStatus::Feasible));
        let mut summaries = Vec::new();
        for threads in [1, 2, 3] {
            let mut got = Vec::new();
            let mut text = String::new();
            let mut summary = pool(threads)
                .install(|| {
                    run_points(
                        &analysis,
                        count,
                        point_of,
                        |block| format!("{}:", block.len()),
                        |records, blocks| {
                            got.extend_from_slice(records);
                            text.extend(blocks.iter().map(String::as_str));
                            Ok(())
                        },
                    )
                })
                .unwrap();
            assert_eq!(got, serial, "{threads} threads");
            // Blocks of FORMAT_BLOCK records, a chunk's last block shorter.
            let blocks: Vec<usize> = text
                .split_terminator(':')
                .map(|b| b.parse().unwrap())
                .collect();
            assert_eq!(blocks.iter().sum::<usize>() as u64, count);
            assert_eq!(blocks[0], FORMAT_BLOCK);
            assert_eq!(summary.threads, threads);
            summary.threads = 0;
            summary.wall_seconds = 0.0;
            summary.points_per_second = 0.0;
            summaries.push(summary);
        }
        assert_eq!(summaries[0].points, count);
        assert!(summaries.windows(2).all(|w| w[0] == w[1]));
    }

    /// Without every point's stiffness figures, the summary is the same to the bit
    /// as with them, on 1 and 2 threads, for the log law (one K per point), the linear
    /// law (one K per case) and with the geometric term (a non-symmetric K); each
    /// record differs only where a figure was proved unable to set an extreme, and in
    /// its per-cable columns, which are not made.
    #[test]
    fn summary_stiffness_figures_do_not_depend_on_the_points_computed() {
        let runs: [(&str, bool); 3] = [("log", false), ("linear", false), ("log", true)];
        for (model, geometric) in runs {
            let sets = [format!("cable.model=\"{model}\""), "grid.step=0.1".into()];
            let config = Config::load("configs/paper.toml".as_ref(), &sets).unwrap();
            let grid = config.grid.clone().unwrap();
            let run = |every_point: bool, threads: usize| {
                let analysis = Analysis::new(&config)
                    .with_geometric_stiffness(geometric)
                    .with_point_stiffness(every_point);
                let mut records = Vec::new();
                let mut s = pool(threads)
                    .install(|| {
                        run_grid(&analysis, &grid, 0..grid.len(), |r| {
                            records.extend_from_slice(r);
                            Ok(())
                        })
                    })
                    .unwrap();
                (s.threads, s.wall_seconds, s.points_per_second) = (0, 0.0, 0.0);
                (s, records)
            };
            let (full, every) = run(true, 1);
            let cs = full.cable.as_ref().unwrap();
            let k_least = cs.min_stiffness.as_ref().unwrap().value;
            let d_most = cs.max_compliance_displacement.as_ref().unwrap().value;
            let e_most = cs.max_elongation.as_ref().unwrap().value;
            let m_most = cs.max_model_difference.as_ref().unwrap().value;
            for threads in [1, 2] {
                let (summary, records) = run(false, threads);
                assert_eq!(
                    summary, full,
                    "{model} geometric={geometric} {threads} threads"
                );
                let (mut skipped, mut lengths_skipped) = (0, 0);
                for (a, b) in every.iter().zip(&records) {
                    let (Some(ca), Some(cb)) = (&a.cable, &b.cable) else {
                        assert_eq!(a, b);
                        continue;
                    };
                    if cb.k_min.to_bits() != ca.k_min.to_bits() {
                        assert_eq!(cb.k_min, f64::INFINITY);
                        assert!(ca.k_min > k_least, "{} skipped", ca.k_min);
                        skipped += 1;
                    }
                    if cb.max_compliance != ca.max_compliance {
                        assert!(ca.max_compliance.unwrap().0 < d_most);
                    }
                    // A length figure left out is below the run's extreme, and what
                    // was found instead is one of the point's (or -inf: none).
                    if cb.max_elongation != ca.max_elongation {
                        assert!(ca.max_elongation.0 < e_most, "{:?}", ca.max_elongation);
                        assert!(cb.max_elongation.0 <= ca.max_elongation.0);
                        lengths_skipped += 1;
                    }
                    if cb.max_model_difference != ca.max_model_difference {
                        assert!(ca.max_model_difference.0 < m_most);
                        assert!(cb.max_model_difference.0 <= ca.max_model_difference.0);
                    }
                    assert!(cb.unstretched.is_empty() && cb.elongation.is_empty());
                    assert!(cb.axial_stiffness.is_empty());
                    assert_eq!(ca.unstretched.len(), config.cable_count());
                    let mut same = b.clone();
                    let c = same.cable.as_mut().unwrap();
                    (c.k_min, c.k_min_direction, c.max_compliance) =
                        (ca.k_min, ca.k_min_direction, ca.max_compliance);
                    (c.max_elongation, c.max_model_difference) =
                        (ca.max_elongation, ca.max_model_difference);
                    (c.unstretched, c.elongation, c.axial_stiffness) = (
                        ca.unstretched.clone(),
                        ca.elongation.clone(),
                        ca.axial_stiffness.clone(),
                    );
                    assert_eq!(&same, a);
                }
                assert!(
                    skipped > every.len() / 2,
                    "{skipped} of {} skipped",
                    every.len()
                );
                assert!(
                    lengths_skipped > every.len() / 2,
                    "{lengths_skipped} of {} with lengths left out",
                    every.len()
                );
            }
        }
    }

    #[test]
    fn run_grid_evaluates_exactly_its_range() {
        let config = Config::load("configs/minimal.toml".as_ref(), &[]).unwrap();
        let analysis = Analysis::new(&config);
        let grid = config.grid.clone().unwrap();
        let mut positions = Vec::new();
        let s = pool(2)
            .install(|| {
                run_grid(&analysis, &grid, 100..150, |records| {
                    positions.extend(records.iter().map(|r| r.position));
                    Ok(())
                })
            })
            .unwrap();
        assert_eq!(s.points, 50);
        let expected: Vec<[f64; 3]> = (100..150).map(|i| grid.point(i)).collect();
        assert_eq!(positions, expected);
    }

    #[test]
    fn a_failing_sink_stops_the_run_with_its_error() {
        let config = Config::load("configs/minimal.toml".as_ref(), &[]).unwrap();
        let analysis = Analysis::new(&config);
        let mut calls = 0;
        let r = pool(2).install(|| {
            run_points(
                &analysis,
                3 * CHUNK as u64,
                |_| [0.0, 0.0, 0.5],
                |_| String::new(),
                |_, _| {
                    calls += 1;
                    Err(Error::Internal("disk full".into()))
                },
            )
        });
        assert!(matches!(r, Err(Error::Internal(m)) if m == "disk full"));
        assert_eq!(calls, 1, "no chunk after the failed one reaches the sink");
    }
}
