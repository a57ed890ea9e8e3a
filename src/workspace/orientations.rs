//! One position over an orientation set ([`crate::orientation`]): the position's
//! record gathered from one evaluation per orientation.

use super::point::{PointEvaluator, PointRecord, PointStatus};
use crate::orientation::{OrientationSet, OrientationTally, Require};

/// Evaluates `position` at every orientation of `set` (under [`Require::All`] up to the
/// first that is not feasible) and gathers the records: under `All`, the failing
/// orientation's record, or the worst orientation's (largest tension) with the smallest
/// tension over all; under `Any`, the least loaded feasible orientation's, or, with none
/// feasible, a solver error if one occurred (nothing is proved then), else the first
/// infeasible orientation's. Recoveries are summed over the orientations evaluated.
pub(super) fn evaluate_set(
    ev: &mut PointEvaluator<'_>,
    position: [f64; 3],
    set: &OrientationSet,
) -> PointRecord {
    let mut feasible = 0u32;
    let mut recoveries = [0u32; 4];
    let mut min_tension = f64::INFINITY;
    let mut kept: Option<PointRecord> = None;
    let mut fallback: Option<PointRecord> = None;
    for (k, rotation) in set.rotations.iter().enumerate() {
        // NB: one evaluation per orientation; a check of the pose belongs here.
        let rec = ev.evaluate_at(position, rotation);
        for (r, n) in recoveries.iter_mut().zip(rec.recoveries) {
            *r += n;
        }
        if rec.status == PointStatus::Feasible {
            feasible += 1;
            min_tension = min_tension.min(rec.min_tension);
            let replace = kept.as_ref().is_none_or(|best| match set.require {
                Require::All => rec.max_tension > best.max_tension,
                Require::Any => rec.max_tension < best.max_tension,
            });
            if replace {
                kept = Some(rec);
            }
            continue;
        }
        if set.require == Require::All {
            return PointRecord {
                recoveries,
                orientations: Some(OrientationTally {
                    feasible,
                    first_failing: Some(k as u32),
                }),
                ..rec
            };
        }
        let better = fallback
            .as_ref()
            .is_none_or(|f| rank_unsettled(rec.status) > rank_unsettled(f.status));
        if better {
            fallback = Some(rec);
        }
    }
    let tally = OrientationTally {
        feasible,
        first_failing: None,
    };
    let mut rec = match kept {
        Some(mut rec) => {
            if set.require == Require::All {
                rec.min_tension = min_tension;
            }
            rec
        }
        None => fallback.unwrap_or_else(|| PointRecord::blank(position, PointStatus::SolverError)),
    };
    rec.recoveries = recoveries;
    rec.orientations = Some(tally);
    rec
}

/// Which record stands for a position none of whose orientations is feasible: a solver
/// error (no proof for that orientation) over an infeasible one over an invalid pose.
fn rank_unsettled(s: PointStatus) -> u8 {
    match s {
        PointStatus::SolverError => 3,
        // NB: interference is as settled as a certified infeasibility.
        PointStatus::Infeasible | PointStatus::Interference => 2,
        PointStatus::InvalidPose => 1,
        PointStatus::Feasible => 0,
    }
}
