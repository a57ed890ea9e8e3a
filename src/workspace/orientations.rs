//! One position over an orientation set ([`crate::orientation`]): the position's
//! record gathered from one evaluation per orientation.

use super::point::{PointEvaluator, PointRecord, PointStatus};
use crate::margin::Closure;
use crate::orientation::{OrientationSet, OrientationTally, Require};

/// Evaluates `position` at every orientation of `set` (under [`Require::All`] up to the
/// first that is not feasible) and gathers the records: under `All`, the failing
/// orientation's record, or the worst orientation's (largest tension) with the smallest
/// tension over all; under `Any`, the least loaded feasible orientation's, or, with none
/// feasible, a solver error if one occurred (nothing is proved then), else the first
/// infeasible orientation's (with the wrench-closure condition, the first of those with
/// the best verdict, so that its cause goes with the set's verdict). Recoveries are
/// summed over the orientations evaluated.
///
/// The capacity margin and the wrench-closure verdict, where asked for, are the set's,
/// not the kept record's ([`SetMeasures`]): under `All` over every orientation of the
/// set (those after the first failure measured without their load cases).
pub(super) fn evaluate_set(
    ev: &mut PointEvaluator<'_>,
    position: [f64; 3],
    set: &OrientationSet,
) -> PointRecord {
    let (want_margin, want_closure) = ev.measures();
    let mut measures = SetMeasures {
        require: set.require,
        margin: want_margin,
        value: None,
        undefined: None,
        closure: None,
    };
    let mut feasible = 0u32;
    let mut recoveries = [0u32; 4];
    let mut min_tension = f64::INFINITY;
    let mut kept: Option<PointRecord> = None;
    let mut fallback: Option<PointRecord> = None;
    for (k, rotation) in set.rotations.iter().enumerate() {
        // NB: one evaluation per orientation; a check of the pose belongs here.
        let rec = ev.evaluate_at(position, rotation);
        measures.add(k, rec.margin, rec.closure);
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
            if want_margin || want_closure {
                for (j, r) in set.rotations.iter().enumerate().skip(k + 1) {
                    let (m, c) = ev.measures_at(position, r);
                    measures.add(j, m, c);
                }
            }
            let mut rec = PointRecord {
                recoveries,
                orientations: Some(OrientationTally {
                    feasible,
                    first_failing: Some(k as u32),
                }),
                ..rec
            };
            measures.apply(&mut rec, set);
            return rec;
        }
        // NB: among equally settled records, the one with the best closure verdict,
        // so that the cause written is that of an orientation with the set's verdict.
        let better = fallback.as_ref().is_none_or(|f| {
            let (r, rf) = (rank_unsettled(rec.status), rank_unsettled(f.status));
            r > rf || (r == rf && closure_rank(rec.closure) < closure_rank(f.closure))
        });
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
    measures.apply(&mut rec, set);
    rec
}

/// The capacity margin and the wrench-closure verdict of a position over an orientation
/// set, gathered orientation by orientation. Under [`Require::All`] the margin is the
/// smallest over the set (undefined where some orientation's is) and the verdict the
/// worst (a proved `open` or `rank_deficient`, then `uncertain`, then `closed`): both
/// say whether every orientation holds. Under [`Require::Any`] the margin is the largest
/// over the orientations where it is defined and the verdict the best: whether some
/// orientation holds. Ties keep the first orientation's.
struct SetMeasures {
    require: Require,
    /// Whether the margin is asked for.
    margin: bool,
    /// The smallest (`All`) or largest (`Any`) margin so far.
    value: Option<f64>,
    /// The first orientation without a margin.
    undefined: Option<usize>,
    /// The worst (`All`) or best (`Any`) verdict so far.
    closure: Option<Closure>,
}

impl SetMeasures {
    /// Takes in orientation `k`'s margin and verdict.
    fn add(&mut self, k: usize, margin: Option<f64>, closure: Option<Closure>) {
        match margin {
            Some(m) => {
                self.value = Some(match (self.value, self.require) {
                    (None, _) => m,
                    (Some(v), Require::All) => v.min(m),
                    (Some(v), Require::Any) => v.max(m),
                });
            }
            None => {
                self.undefined.get_or_insert(k);
            }
        }
        if let Some(c) = closure {
            let replace = self.closure.is_none_or(|old| match self.require {
                Require::All => unclosed_rank(c) > unclosed_rank(old),
                Require::Any => unclosed_rank(c) < unclosed_rank(old),
            });
            if replace {
                self.closure = Some(c);
            }
        }
    }

    /// Writes the set's margin and verdict into `rec`, the record standing for the
    /// position; a detail about a margin is the set's.
    fn apply(&self, rec: &mut PointRecord, set: &OrientationSet) {
        if self.margin {
            rec.margin = match (self.require, self.undefined) {
                (Require::All, Some(_)) => None,
                _ => self.value,
            };
            let margin_detail = rec.detail.is_empty() || rec.detail.starts_with("margin: ");
            if margin_detail {
                rec.detail = match (rec.margin, self.undefined) {
                    (None, Some(k)) => {
                        let [r, p, y] = set.rpy[k];
                        format!(
                            "margin: none at orientation {k} of the set (roll {r}, pitch {p}, yaw {y} rad)"
                        )
                    }
                    _ => String::new(),
                };
            }
        }
        if self.closure.is_some() {
            rec.closure = self.closure;
        }
    }
}

/// How far a wrench-closure verdict is from `closed`: a proved failure (2), no proof
/// either way (1), closed (0).
fn unclosed_rank(c: Closure) -> u8 {
    match c {
        Closure::Open | Closure::RankDeficient => 2,
        Closure::Uncertain => 1,
        Closure::Closed => 0,
    }
}

/// [`unclosed_rank`] of a verdict that may be missing (not asked for, or an invalid
/// pose): missing ranks last.
fn closure_rank(c: Option<Closure>) -> u8 {
    c.map_or(3, unclosed_rank)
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
