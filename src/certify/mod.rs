//! The certified workspace: boxes of positions proven wrench-feasible at every point
//! (`in`), proven infeasible at every point (`out`), or `undecided`, by interval
//! analysis (Gouttefarde, Merlet and Daney, ICRA 2007; Gouttefarde, Daney and Merlet,
//! IEEE T-RO 27(1), 2011). docs/certify.md describes the method.
//!
//! Over a box `X` of platform centres (the orientation fixed), the pulley kinematics
//! and the structure matrix (docs/model.md 2, 3) are evaluated in outward-rounded interval
//! arithmetic ([`crate::interval`]), values and gradients ([`Dual`]): every quantity
//! built from the columns is then enclosed over the box in the centred form, its value
//! at the centre plus its gradient's enclosure times the step. The required wrench of
//! each load case does not depend on the position.
//!
//! - `in` ([`Certifier::check`]): for every load case, tensions at the centre, six
//!   independent cables that follow the position while the others keep their
//!   tensions, and an interval bound (the residual form of the linear system) that
//!   keeps the six within the limits at every position of the box;
//! - `out`: the facet of the available wrench set that the wrench lies farthest
//!   beyond at the centre (the hyperplane shifting of [`crate::margin`]), its normal
//!   `c` fixed, and the support function `h(c, x)` bounded below `c . w` over the box:
//!   then no tensions balance the wrench anywhere in it.
//!
//! A box passing neither test is bisected (largest side first) down to the depth asked
//! for. A box whose enclosure reaches an invalid pose (the anchor at the pulley, a
//! swivel undefined) or a point where the kinematics is not differentiable is
//! `undecided`. docs/certify.md has the method in full.

use crate::config::Config;
use crate::distribution::{Outcome, TensionDistributor, TensionLimits};
use crate::error::{Error, Result};
use crate::interval::{Dual, Enclosure, Interval};
use crate::kinematics::GEOMETRY_EPS;
use nalgebra::{DMatrix, Vector6};
use rayon::prelude::*;

pub mod boxmap;
pub mod run;

/// The deepest bisection accepted: `2^30` leaves of a fully undecided box.
pub const MAX_DEPTH: u32 = 30;

/// The most boxes one level may hold before the run is refused (memory).
pub const MAX_LEVEL_BOXES: usize = 1 << 24;

/// The safety margin of `out`, relative to the wrench scale
/// `|w_k| + max(|t_min|, |t_max|) sum_i |w_i|`: the required wrench must lie beyond a
/// facet by more than this, so that the point analysis (whose tension QP accepts
/// residuals of 1e-6 of `|w|_inf`, docs/model.md 5, and rounding of 1e-12 of the products)
/// finds every point of an `out` box infeasible too.
pub const OUT_MARGIN: f64 = 1e-5;

/// The safety margin of `in`, relative to the tension range `t_max - t_min`: every
/// tension bound of the proof stays this far inside the limits, so that the point
/// analysis's QP, which works to about 1e-9 of the problem's scale, finds tensions
/// there.
pub const IN_MARGIN: f64 = 1e-6;

/// The most cables certified: the test visits every set of five, `C(n, 5)` of them
/// (792 for 12 cables).
pub const MAX_CABLES: usize = 12;

/// An axis-aligned box of platform centres (m), `lo <= hi` on each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// The lower corner.
    pub lo: [f64; 3],
    /// The upper corner.
    pub hi: [f64; 3],
}

impl Region {
    /// The box as three intervals.
    pub fn intervals(&self) -> [Interval; 3] {
        [0, 1, 2].map(|a| Interval::new(self.lo[a], self.hi[a]))
    }

    /// The centre (rounded, inside the box).
    pub fn centre(&self) -> [f64; 3] {
        self.intervals().map(Interval::mid)
    }

    /// The two halves across the largest side (the first such axis on a tie).
    pub fn bisect(&self) -> (Region, Region) {
        let mut axis = 0;
        for a in 1..3 {
            if self.hi[a] - self.lo[a] > self.hi[axis] - self.lo[axis] {
                axis = a;
            }
        }
        let mid = Interval::new(self.lo[axis], self.hi[axis]).mid();
        let (mut left, mut right) = (*self, *self);
        left.hi[axis] = mid;
        right.lo[axis] = mid;
        (left, right)
    }
}

/// A proof that no position of a box is wrench-feasible: a facet of the available
/// wrench set, one side of which holds the required wrench of one load case at every
/// position of the box while the cables' wrenches stay on the other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// The load case that cannot be balanced anywhere in the box.
    pub case: usize,
    /// The five cables (indices, increasing) whose columns span the facet.
    pub cables: [usize; 5],
    /// Which side: `true` for the normal `+c_S` (the wrench beyond the facet at the
    /// largest `c_S . w`), `false` for `-c_S`.
    pub positive: bool,
    /// A lower bound over the box of the wrench's distance beyond the facet's
    /// hyperplane (N, with moments in N m in the same Euclidean norm).
    pub excess: f64,
}

/// The label of a box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Every position inside is wrench-feasible for every load case.
    In,
    /// No position inside is wrench-feasible, with the proof.
    Out(Separation),
    /// Neither could be proved.
    Undecided,
}

impl Verdict {
    /// The name in output: `in`, `out` or `undecided`.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::In => "in",
            Verdict::Out(_) => "out",
            Verdict::Undecided => "undecided",
        }
    }
}

/// A leaf of the bisection: a box, its label and its depth (0 for the whole extent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf {
    /// The box.
    pub region: Region,
    /// Its label.
    pub verdict: Verdict,
    /// How many bisections made it.
    pub depth: u32,
}

/// A cable as the enclosure needs it: the moment arm `R e_i`, the pulley point, radius
/// and axis.
#[derive(Debug, Clone, Copy)]
struct Cable {
    arm: [f64; 3],
    point: [f64; 3],
    radius: f64,
    axis: [f64; 3],
}

/// One interval column `[u; (R e) x u]` of the structure matrix.
pub type IColumn = [Interval; 6];

/// What the proof does not cover in `config`, as the message of the refusal; `None`
/// when it covers it: a rigid body of at least 6 cables balancing all six wrench
/// components at one orientation, straight cables (rigid, linear or log tension
/// models, which leave the verdict to the structure matrix, docs/model.md 6), wrench
/// feasibility as the condition, and no interference checks.
pub fn unsupported(config: &Config) -> Option<String> {
    use crate::cable::TensionModel;
    let n = config.cable_count();
    if n > MAX_CABLES {
        return Some(format!(
            "{n} cables: the certified workspace visits every set of five cables and takes at most {MAX_CABLES}"
        ));
    }
    if n < 6 || crate::underactuated::Statics::new(config).is_some() {
        return Some(format!(
            "a robot of {n} cables is under-actuated: the certified workspace needs a fully constrained robot of at least 6 cables"
        ));
    }
    if crate::underactuated::is_point_mass(config) {
        return Some("every anchor is at the centre of mass (a point mass, whose moment rows vanish): the certified workspace covers a rigid platform balancing all six wrench components".into());
    }
    if config.motion.rows().len() < 6 {
        return Some(format!(
            "motion \"{}\" balances only some wrench components; the certified workspace covers the 6D motion pattern only",
            config.motion.name()
        ));
    }
    if config.orientation_set.is_some() {
        return Some("an [orientation_set] is not covered: the certified workspace is proved at the fixed platform.orientation".into());
    }
    if config.cable.model == TensionModel::Catenary {
        return Some("the catenary cable model is not covered: the proof encloses the straight-cable structure matrix (rigid, linear or log models)".into());
    }
    if config.condition != crate::config::Condition::WrenchFeasible {
        return Some("only the wrench-feasible condition is certified, not [analysis] condition = \"wrench_closure\"".into());
    }
    if config.interference.is_active() {
        return Some("interference checks ([interference]) are not covered by the proof: remove them to certify the wrench-feasible workspace".into());
    }
    None
}

/// The certification of one config: its cables and wrenches, ready for boxes.
pub struct Certifier {
    cables: Vec<Cable>,
    wrenches: Vec<Vector6<f64>>,
    limits: TensionLimits,
    solver: crate::distribution::SolverSettings,
    /// `(J, [(J without j, j, negative)])` for every set `J` of 2 to 5 rows (bit masks),
    /// by size: the terms of `(A ^ v)_J = sum_j (-1)^{#(l in J, l > j)} A_{J - j} v_j`.
    wedge: [Vec<(u8, WedgeTerms)>; 4],
}

/// The terms of one component `J` of a wedge product `A ^ v`: `(J without j, j,
/// negative)` for each row `j` of `J`.
type WedgeTerms = Vec<(u8, u8, bool)>;

/// The shares of the tension range by which the fallback tension candidates stay
/// inside both limits ([`Certifier::check`]).
const SHRINK: [f64; 3] = [0.2, 0.05, 0.01];

/// Per-thread buffers of [`Certifier::check`]: the interval columns, the tension
/// solvers of the candidates, the midpoint matrix and a tension vector.
pub struct Scratch {
    columns: Vec<IColumn>,
    centre: Vec<IColumn>,
    gradients: Vec<Gradient>,
    centre_feasible: Vec<bool>,
    shrunk: Vec<TensionDistributor>,
    w0: DMatrix<f64>,
    t: Vec<f64>,
}

/// The partial derivatives `d w_i / d x_a` of one column over a box, by row and axis.
pub type Gradient = [[Interval; 3]; 6];

/// The numbers the wedge products are computed in: reals at a point, intervals over
/// a box.
trait Wedge:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Neg<Output = Self>
{
    fn zero() -> Self;
}

impl Wedge for f64 {
    fn zero() -> Self {
        0.0
    }
}

impl Wedge for Interval {
    fn zero() -> Self {
        Interval::point(0.0)
    }
}

impl Certifier {
    /// The certification of `config`, or the refusal of what it does not cover
    /// ([`unsupported`]).
    pub fn new(config: &Config) -> Result<Self> {
        if let Some(why) = unsupported(config) {
            return Err(Error::Mismatch(format!("certify: {why}")));
        }
        let analysis = crate::workspace::Analysis::new(config);
        let cables = config
            .routes
            .iter()
            .map(|r| {
                // NB: the same floating-point arm as the point analysis computes.
                let arm = config.orientation * r.anchor;
                Cable {
                    arm: [arm.x, arm.y, arm.z],
                    point: [r.pulley.point.x, r.pulley.point.y, r.pulley.point.z],
                    radius: r.pulley.radius,
                    axis: [r.pulley.axis.x, r.pulley.axis.y, r.pulley.axis.z],
                }
            })
            .collect();
        let wedge = [2u32, 3, 4, 5].map(|size| {
            (0u8..64)
                .filter(|m| m.count_ones() == size)
                .map(|m| {
                    let terms = (0u8..6)
                        .filter(|j| m & (1 << j) != 0)
                        .map(|j| (m & !(1 << j), j, (m >> (j + 1)).count_ones() % 2 == 1))
                        .collect();
                    (m, terms)
                })
                .collect()
        });
        Ok(Certifier {
            cables,
            wrenches: analysis.wrenches.clone(),
            limits: config.limits,
            solver: config.solver.clone(),
            wedge,
        })
    }

    /// The interval columns of the structure matrix over `region`; `None` where the
    /// enclosure reaches an invalid pose (docs/model.md 2) of some cable.
    pub fn enclose(&self, region: &Region, columns: &mut Vec<IColumn>) -> Option<()> {
        let x = region.intervals();
        columns.clear();
        for c in &self.cables {
            columns.push(enclose_column(c, &x)?);
        }
        Some(())
    }

    /// The gradients of the columns of the structure matrix over `region` (each
    /// column's partial derivatives by the platform centre's coordinates); `None`
    /// where the box may hold an invalid pose or a point where a column is not
    /// differentiable.
    pub fn enclose_gradients(&self, region: &Region, gradients: &mut Vec<Gradient>) -> Option<()> {
        let x = region.intervals();
        let xd = [0, 1, 2].map(|a| Dual::coordinate(&x, a));
        gradients.clear();
        for c in &self.cables {
            let col = enclose_column(c, &xd)?;
            gradients.push(col.map(|v| v.g));
        }
        Some(())
    }

    /// Buffers for [`Certifier::check`], one per thread.
    pub fn scratch(&self) -> Scratch {
        let n = self.cables.len();
        let range = self.limits.max - self.limits.min;
        let shrunk = SHRINK
            .iter()
            .map(|f| {
                let limits = TensionLimits {
                    min: self.limits.min + f * range,
                    max: self.limits.max - f * range,
                };
                // NB: the exact method alone: a candidate it cannot settle is only a
                // candidate less, and clarabel costs some 50 times more per solve.
                let mut solver = self.solver.clone();
                solver.method = crate::distribution::SolverMethod::Nullspace;
                TensionDistributor::new(n, limits, solver)
            })
            .collect();
        Scratch {
            columns: Vec::with_capacity(n),
            centre: Vec::with_capacity(n),
            gradients: Vec::with_capacity(n),
            centre_feasible: Vec::new(),
            shrunk,
            w0: DMatrix::zeros(6, n),
            t: vec![0.0; n],
        }
    }

    /// The label of `region`, proved over all of it: `in` by tensions
    /// (`Certifier::prove`), `out` by a separating facet
    /// (`Certifier::separate`), both in the centred form over the box (docs/certify.md).
    pub fn check(&self, region: &Region, scratch: &mut Scratch) -> Verdict {
        let x0 = region.centre();
        let centre = Region { lo: x0, hi: x0 };
        if self.enclose(region, &mut scratch.columns).is_none()
            || self.enclose(&centre, &mut scratch.centre).is_none()
            || self
                .enclose_gradients(region, &mut scratch.gradients)
                .is_none()
        {
            return Verdict::Undecided;
        }
        let step: [Interval; 3] =
            std::array::from_fn(|a| Interval::new(region.lo[a], region.hi[a]) - x0[a]);
        if self.tensions_inside(&step, scratch) {
            return Verdict::In;
        }
        match self.separate(&step, scratch) {
            Some(s) => Verdict::Out(s),
            None => Verdict::Undecided,
        }
    }

    /// The `out` test: for each load case, the facet of the available wrench set at
    /// the box's centre that the required wrench is farthest beyond (the sets of five
    /// cables, docs/model.md 5), and its normal `c` kept fixed over the box: if
    /// `h(c) = sum_i max(t_min c.w_i(x), t_max c.w_i(x)) < c.w` at every `x`, where
    /// `h` is the support function of the available wrench set, then `c` separates
    /// `w` from that set at every position (no rank condition is needed: any fixed
    /// direction proves it). `c.w_i(x)` is enclosed in the centred form.
    fn separate(&self, step: &[Interval; 3], s: &Scratch) -> Option<Separation> {
        let cases = self.wrenches.len();
        // NB: a case balanced at the centre cannot be separated over the box; the
        // facets are not enumerated when every case is.
        if s.centre_feasible.len() == cases && s.centre_feasible.iter().all(|&f| f) {
            return None;
        }
        // The most violated facet at the centre for each case: (distance / |c|, c,
        // set, side).
        let mut best: Vec<(f64, [f64; 6], [usize; 5], bool)> =
            vec![(0.0, [0.0; 6], [0; 5], true); cases];
        let n = s.centre.len();
        let (lo, hi) = (self.limits.min, self.limits.max);
        let centre: Vec<[f64; 6]> = s.centre.iter().map(|col| col.map(|v| v.mid())).collect();
        self.each_facet(&centre, &mut |c: &[f64; 6], others| {
            let c = *c;
            let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 0.0 {
                return true;
            }
            let (mut hp, mut hm) = (0.0, 0.0);
            for &i in others {
                let g: f64 = (0..6).map(|r| c[r] * centre[i][r]).sum();
                hp += (lo * g).max(hi * g);
                hm += (-lo * g).max(-hi * g);
            }
            for (k, w) in self.wrenches.iter().enumerate() {
                let cw: f64 = (0..6).map(|r| c[r] * w[r]).sum();
                for (d, positive) in [(hp - cw, true), (hm + cw, false)] {
                    let v = d / norm;
                    if v < best[k].0 {
                        let mut set = [0; 5];
                        let mut j = 0;
                        for i in 0..n {
                            if !others.contains(&i) && j < 5 {
                                set[j] = i;
                                j += 1;
                            }
                        }
                        let sign = if positive { 1.0 } else { -1.0 };
                        best[k] = (v, c.map(|x| sign * x), set, positive);
                    }
                }
            }
            true
        });
        let t_abs = lo.abs().max(hi.abs());
        let col_norms: f64 = s
            .columns
            .iter()
            .map(|col| col.iter().map(|v| v.mag() * v.mag()).sum::<f64>().sqrt())
            .sum();
        let zero = Interval::point(0.0);
        for (k, (v, c, set, positive)) in best.iter().enumerate() {
            if v.is_nan() || *v >= 0.0 || s.centre_feasible.get(k) == Some(&true) {
                continue;
            }
            let mut h = zero;
            for i in 0..n {
                let mut g = (0..6).fold(zero, |a, r| a + s.centre[i][r] * c[r]);
                for (a, st) in step.iter().enumerate() {
                    let slope = (0..6).fold(zero, |acc, r| acc + s.gradients[i][r][a] * c[r]);
                    g = g + slope * *st;
                }
                h = h + g.max_scaled(lo, hi);
            }
            let w = &self.wrenches[k];
            let cw = (0..6).fold(zero, |a, r| a + Interval::point(c[r]) * w[r]);
            let d = h - cw;
            // NB: an upper bound of |c|.
            let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt() * (1.0 + 1e-12);
            let margin = OUT_MARGIN * (w.norm() + t_abs * col_norms) * norm;
            if d.is_finite() && d.hi < -margin {
                return Some(Separation {
                    case: k,
                    cables: *set,
                    positive: *positive,
                    excess: -d.hi / norm,
                });
            }
        }
        None
    }

    /// The `in` test by tensions: for every load case, a tension vector `t0` found at
    /// the box's centre, and a proof ([`Certifier::prove`]) that at every position of
    /// the box the tensions of six of the cables can follow the position within the
    /// limits while the others keep `t0`.
    fn tensions_inside(&self, step: &[Interval; 3], s: &mut Scratch) -> bool {
        let n = s.centre.len();
        for (i, col) in s.centre.iter().enumerate() {
            for (a, v) in col.iter().enumerate() {
                s.w0[(a, i)] = v.mid();
            }
        }
        let mid = 0.5 * (self.limits.min + self.limits.max);
        let (lo, hi) = (self.limits.min, self.limits.max);
        s.centre_feasible.clear();
        s.centre_feasible.resize(self.wrenches.len(), false);
        'cases: for (k, w) in self.wrenches.iter().enumerate() {
            // NB: the least change from mid-range tensions, t_m + W0^+ (w - W0 t_m):
            // the most central candidate when it is within the limits.
            let w0 = &s.w0;
            let gram = w0 * w0.transpose();
            let residual = w - w0 * nalgebra::DVector::from_element(n, mid);
            if let Some(g) = nalgebra::Matrix6::from_iterator(gram.iter().copied()).try_inverse() {
                let change = w0.transpose() * (g * residual);
                for i in 0..n {
                    s.t[i] = mid + change[i];
                }
                // NB: tensions within the limits at the centre (up to the rounding of
                // the product, far below the out margin) rule out `out` for this case.
                s.centre_feasible[k] = s.t.iter().all(|&t| lo <= t && t <= hi);
                if self.prove(&s.centre, &s.gradients, step, w0, w, &s.t) {
                    continue 'cases;
                }
            }
            // NB: then tensions at least a share of the range inside both limits.
            for d in &mut s.shrunk {
                if d.solve(w0, w, &mut s.t).outcome == Outcome::Feasible {
                    s.centre_feasible[k] = true;
                    if self.prove(&s.centre, &s.gradients, step, w0, w, &s.t) {
                        continue 'cases;
                    }
                }
            }
            return false;
        }
        true
    }

    /// Whether tensions within the limits balance `w` at every position `x0 + h` of a
    /// box, `h` in `step`, given the columns at `x0` (`centre`), their gradients over
    /// the box and `t0`, any tensions near a solution at the midpoint matrix `w0`.
    ///
    /// Six independent cables of most slack at the centre (`independent_six`), `B`,
    /// follow the position and the others keep `t0`: the six solve
    /// `A(x) t_B = b(x)` with `A = W_B(x)` and `b = w - W_N(x) t0_N`. With
    /// `C = W0_B^-1` and `E(x) = C A(x) - I`, `rho >= |E(x)|_inf` and `rho < 1` make
    /// every `A(x)` regular, and `e = t_B - t0_B` solves `e = y - E e` with
    /// `y(x) = C (b - A t0_B) = C (w - W(x) t0)`: hence `|e|_inf <= |y|_inf / (1 - rho)
    /// = delta` and `e_i` in `y_i + [-1, 1] sum_k |E_ik| delta` (the residual form
    /// of interval linear systems; Neumaier, *Interval Methods for Systems of
    /// Equations*, 1990, ch. 4). `y` and `E` are enclosed in the centred form (each
    /// entry's value at `x0` plus its gradient over the box times `h`), which keeps
    /// the dependence of all cables on the same position. Every `t_B` within the
    /// limits, with the `in` margin, proves the box.
    fn prove(
        &self,
        centre: &[IColumn],
        gradients: &[Gradient],
        step: &[Interval; 3],
        w0: &DMatrix<f64>,
        w: &Vector6<f64>,
        t0: &[f64],
    ) -> bool {
        let n = centre.len();
        let (lo, hi) = (self.limits.min, self.limits.max);
        let m = IN_MARGIN * (hi - lo);
        let slack: Vec<f64> = t0.iter().map(|&t| (t - lo).min(hi - t)).collect();
        if slack.iter().any(|&s| s.is_nan() || s <= m) {
            return false;
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| slack[b].total_cmp(&slack[a]));
        let Some(basis) = independent_six(w0, &order) else {
            return false;
        };
        let basis = &basis[..];
        let mut a0 = nalgebra::Matrix6::zeros();
        for (k, &j) in basis.iter().enumerate() {
            for r in 0..6 {
                a0[(r, k)] = w0[(r, j)];
            }
        }
        let Some(c) = a0.try_inverse() else {
            return false;
        };
        let zero = Interval::point(0.0);
        // The centred form of a row of C times a function of x: its value at x0 plus
        // its gradient over the box times the step.
        let centred = |value: &dyn Fn(usize) -> Interval,
                       grad: &dyn Fn(usize, usize) -> Interval,
                       i: usize| {
            let mut v = (0..6).fold(zero, |v, r| v + value(r) * c[(i, r)]);
            for (a, h) in step.iter().enumerate() {
                let g = (0..6).fold(zero, |v, r| v + grad(r, a) * c[(i, r)]);
                v = v + g * *h;
            }
            v
        };
        // y = C (w - W(x) t0).
        let y: [Interval; 6] = std::array::from_fn(|i| {
            centred(
                &|r| (0..n).fold(Interval::point(w[r]), |v, j| v - centre[j][r] * t0[j]),
                &|r, a| (0..n).fold(zero, |v, j| v - gradients[j][r][a] * t0[j]),
                i,
            )
        });
        // |E_ik| bounded above, by row.
        let mut e_mag = [[0.0f64; 6]; 6];
        let mut rho = 0.0f64;
        for (i, row) in e_mag.iter_mut().enumerate() {
            let mut sum = zero;
            for (k, &j) in basis.iter().enumerate() {
                let mut e = centred(&|r| centre[j][r], &|r, a| gradients[j][r][a], i);
                if i == k {
                    e = e - 1.0;
                }
                row[k] = e.mag();
                sum = sum + Interval::point(row[k]);
            }
            rho = rho.max(sum.hi);
        }
        if rho.is_nan() || rho >= 1.0 {
            return false;
        }
        let y_max = y.iter().fold(0.0f64, |a, v| a.max(v.mag()));
        let Some(delta) = Interval::point(y_max).checked_div(Interval::point(1.0) - rho) else {
            return false;
        };
        // NB: |e| <= d componentwise implies |e_i| <= |y_i| + sum_k |E_ik| d_k, which
        // is <= d_i again from d = delta: each sweep keeps a bound and tightens it.
        let mut d = [delta.hi; 6];
        for _ in 0..3 {
            for i in 0..6 {
                let s = (0..6).fold(Interval::point(y[i].mag()), |a, k| {
                    a + Interval::point(e_mag[i][k]) * d[k]
                });
                d[i] = d[i].min(s.hi);
            }
        }
        basis.iter().enumerate().all(|(i, &j)| {
            let bound = (0..6)
                .fold(zero, |a, k| a + Interval::point(e_mag[i][k]) * d[k])
                .hi;
            let t = y[i] + Interval::new(-bound, bound) + t0[j];
            t.is_finite() && t.lo - lo > m && hi - t.hi > m
        })
    }

    /// The smallest lower bound, over the sets of five cables, both signs and every
    /// load case, of the normalised signed distance `d / |c_S|` (N) over the interval
    /// columns; at a single position (point intervals) the capacity margin of
    /// [`crate::margin`] with a moment scale of 1 m, up to rounding. `None` when a
    /// normal's enclosure holds 0.
    pub fn margin_lower_bound(&self, columns: &[IColumn]) -> Option<f64> {
        let mut best = f64::INFINITY;
        let mut zero = false;
        self.each_facet(columns, &mut |c, others| {
            let norm = c
                .iter()
                .map(|v| v.sqr())
                .fold(Interval::point(0.0), |a, b| a + b);
            let Some(norm) = norm.sqrt().filter(|n| n.lo > 0.0) else {
                zero = true;
                return true;
            };
            let (hp, hm) = self.supports(c, others, columns);
            for w in &self.wrenches {
                let cw = dot6(c, w);
                for d in [hp - cw, hm + cw] {
                    let v = if d.lo >= 0.0 {
                        d.lo / norm.hi
                    } else {
                        d.lo / norm.lo
                    };
                    best = best.min(v);
                }
            }
            true
        });
        (!zero).then_some(best)
    }

    /// The support functions `h(+c)` and `h(-c)` of the available wrench set over the
    /// cables `others` (those not spanning the facet; the others give exactly 0).
    fn supports(
        &self,
        c: &[Interval; 6],
        others: &[usize],
        columns: &[IColumn],
    ) -> (Interval, Interval) {
        let (lo, hi) = (self.limits.min, self.limits.max);
        let mut hp = Interval::point(0.0);
        let mut hm = Interval::point(0.0);
        for &i in others {
            let g = dot6i(c, &columns[i]);
            hp = hp + g.max_scaled(lo, hi);
            hm = hm + g.max_scaled(-hi, -lo);
        }
        (hp, hm)
    }

    /// Calls `f(c_S, cables not in S)` for every set `S` of five cables, in
    /// lexicographic order, until it returns false. The wedge products of the sets'
    /// prefixes are shared.
    fn each_facet<T: Wedge>(
        &self,
        columns: &[[T; 6]],
        f: &mut dyn FnMut(&[T; 6], &[usize]) -> bool,
    ) {
        let n = columns.len();
        if n < 5 {
            return;
        }
        let mut levels = vec![[T::zero(); 64]; 5];
        let mut chosen = [0usize; 5];
        let mut others = Vec::with_capacity(n);
        self.descend(columns, 0, 0, &mut levels, &mut chosen, &mut others, f);
    }

    #[allow(clippy::too_many_arguments)]
    fn descend<T: Wedge>(
        &self,
        columns: &[[T; 6]],
        k: usize,
        start: usize,
        levels: &mut [[T; 64]],
        chosen: &mut [usize; 5],
        others: &mut Vec<usize>,
        f: &mut dyn FnMut(&[T; 6], &[usize]) -> bool,
    ) -> bool {
        let n = columns.len();
        for i in start..=n - (5 - k) {
            chosen[k] = i;
            let (done, rest) = levels.split_at_mut(k);
            let next = &mut rest[0];
            let v = &columns[i];
            if k == 0 {
                for r in 0..6 {
                    next[1 << r] = v[r];
                }
            } else {
                let prev = &done[k - 1];
                for (mask, terms) in &self.wedge[k - 1] {
                    let mut s = T::zero();
                    for &(sub, j, negative) in terms {
                        let p = prev[sub as usize] * v[j as usize];
                        s = if negative { s - p } else { s + p };
                    }
                    next[*mask as usize] = s;
                }
            }
            if k == 4 {
                // NB: c_r = (-1)^(5 - r) A_{all rows but r}, so that c . v = det[W_S, v].
                let a = &levels[4];
                let c: [T; 6] = std::array::from_fn(|r| {
                    let v = a[63 & !(1 << r)];
                    if (5 - r) % 2 == 1 {
                        -v
                    } else {
                        v
                    }
                });
                others.clear();
                others.extend((0..n).filter(|j| !chosen.contains(j)));
                if !f(&c, others) {
                    return false;
                }
            } else if !self.descend(columns, k + 1, i + 1, levels, chosen, others, f) {
                return false;
            }
        }
        true
    }
}

/// Six columns of `w` taken greedily in `order` (most slack first), each kept when it
/// is far from the span of those kept before (a tenth of its norm, then any
/// independence at all if that leaves fewer than six); `None` when `w` has rank < 6.
fn independent_six(w: &DMatrix<f64>, order: &[usize]) -> Option<Vec<usize>> {
    for threshold in [0.1, 1e-6] {
        let mut kept = Vec::with_capacity(6);
        let mut basis: Vec<Vector6<f64>> = Vec::with_capacity(6);
        for &j in order {
            let v = Vector6::from_fn(|r, _| w[(r, j)]);
            let norm = v.norm();
            let mut r = v;
            for q in &basis {
                r -= q * q.dot(&r);
            }
            let rn = r.norm();
            if rn > threshold * norm {
                basis.push(r / rn);
                kept.push(j);
                if kept.len() == 6 {
                    return Some(kept);
                }
            }
        }
    }
    None
}

/// `c . w` of an interval 6-vector and a real one.
fn dot6(c: &[Interval; 6], w: &Vector6<f64>) -> Interval {
    let mut s = Interval::point(0.0);
    for a in 0..6 {
        s = s + c[a] * w[a];
    }
    s
}

/// `c . w` of two interval 6-vectors.
fn dot6i(c: &[Interval; 6], w: &IColumn) -> Interval {
    let mut s = Interval::point(0.0);
    for a in 0..6 {
        s = s + c[a] * w[a];
    }
    s
}

/// The validity threshold of the enclosure: twice the point analysis's, so that a
/// pose proved valid in real arithmetic is valid after the point analysis's rounding.
const SAFE_EPS: f64 = 2.0 * GEOMETRY_EPS;

/// The column of one cable over the box `x` of platform centres, given as numbers
/// of type `T` (intervals, or intervals with their gradients): docs/model.md 2 and 3 in
/// interval arithmetic; `None` where the box may hold an invalid pose.
fn enclose_column<T: Enclosure>(c: &Cable, x: &[T; 3]) -> Option<[T; 6]> {
    let d: [T; 3] = [0, 1, 2].map(|a| (x[a] + c.arm[a]) - c.point[a]);
    let mut u: [T; 3] = d;
    if c.radius == 0.0 {
        let len = (d[0].sqr() + d[1].sqr() + d[2].sqr()).sqrt()?;
        if len.value().lo <= SAFE_EPS {
            return None;
        }
        for a in 0..3 {
            u[a] = (-d[a]).checked_div(len)?;
        }
    } else {
        let r = c.radius;
        let k = &c.axis;
        let dz = d[0] * k[0] + d[1] * k[1] + d[2] * k[2];
        let p: [T; 3] = [0, 1, 2].map(|a| d[a] - dz * k[a]);
        let dxy = (p[0].sqr() + p[1].sqr() + p[2].sqr()).sqrt()?;
        if dxy.value().lo <= SAFE_EPS {
            return None;
        }
        let e = dxy - r;
        let d2 = e.sqr() + dz.sqr();
        let big_d = d2.sqrt()?;
        if (big_d.value() - r).lo <= SAFE_EPS {
            return None;
        }
        let lc = (d2 - r * r).sqrt()?;
        if lc.value().lo <= SAFE_EPS {
            return None;
        }
        let cos_g = (e * r - dz * lc).checked_div(d2)?;
        let sin_g = (dz * r + e * lc).checked_div(d2)?;
        let along = (cos_g + 1.0) * r;
        for a in 0..3 {
            let s = p[a].checked_div(dxy)?.clamp_to(-1.0, 1.0);
            u[a] = (s * along + sin_g * (r * k[a]) - d[a]).checked_div(lc)?;
        }
    }
    // NB: u is a unit vector, so each component is in [-1, 1] whatever the enclosure.
    let u = u.map(|v| v.clamp_to(-1.0, 1.0));
    let arm = &c.arm;
    let m = [
        u[2] * arm[1] - u[1] * arm[2],
        u[0] * arm[2] - u[2] * arm[0],
        u[1] * arm[0] - u[0] * arm[1],
    ];
    let col = [u[0], u[1], u[2], m[0], m[1], m[2]];
    col.iter().all(|v| v.value().is_finite()).then_some(col)
}

/// The interval columns over `region` of the cables of `config` at its orientation, for
/// tests and callers outside a [`Certifier`]; `None` where the box may hold an invalid
/// pose.
pub fn enclose_columns(config: &Config, region: &Region) -> Option<Vec<IColumn>> {
    let c = Certifier::new(config).ok()?;
    let mut cols = Vec::new();
    c.enclose(region, &mut cols)?;
    Some(cols)
}

/// The leaves of the bisection of `root` down to `depth` levels, in depth-first order
/// (the first half before the second), labelled by `certifier`. `progress` is called
/// after each level with the depth done and the boxes labelled so far.
pub fn certify(
    certifier: &Certifier,
    root: Region,
    depth: u32,
    progress: &(dyn Fn(u32, u64) + Sync),
) -> Result<Vec<Leaf>> {
    if depth > MAX_DEPTH {
        return Err(Error::option(
            "certify",
            depth,
            format!("the depth must be in 0..={MAX_DEPTH}"),
        ));
    }
    // NB: a box's path (its halves, first = 0, from the root) left-aligned in 64 bits
    // orders the leaves depth first whatever the threads did.
    let mut level: Vec<(Region, u64)> = vec![(root, 0)];
    let mut leaves: Vec<(u64, Leaf)> = Vec::new();
    let mut done = 0u64;
    for d in 0..=depth {
        let verdicts: Vec<Verdict> = level
            .par_iter()
            .map_init(|| certifier.scratch(), |s, (r, _)| certifier.check(r, s))
            .collect();
        done += level.len() as u64;
        let mut next = Vec::new();
        for ((region, path), verdict) in level.into_iter().zip(verdicts) {
            if verdict == Verdict::Undecided && d < depth {
                let (a, b) = region.bisect();
                let bit = 1u64 << (63 - d);
                next.push((a, path));
                next.push((b, path | bit));
            } else {
                leaves.push((
                    path,
                    Leaf {
                        region,
                        verdict,
                        depth: d,
                    },
                ));
            }
        }
        progress(d, done);
        if next.len() > MAX_LEVEL_BOXES {
            return Err(Error::option(
                "certify",
                depth,
                format!(
                    "level {} would hold {} undecided boxes (at most {MAX_LEVEL_BOXES}): choose a smaller depth",
                    d + 1,
                    next.len()
                ),
            ));
        }
        level = next;
        if level.is_empty() {
            break;
        }
    }
    leaves.sort_by_key(|(p, l)| (*p, l.depth));
    Ok(leaves.into_iter().map(|(_, l)| l).collect())
}

/// The volumes of a box map (m^3).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Volumes {
    /// The whole extent.
    pub total: f64,
    /// Boxes proved feasible: a lower bound of the feasible volume.
    pub inner: f64,
    /// Boxes proved infeasible.
    pub out: f64,
    /// Boxes not decided.
    pub undecided: f64,
    /// `inner + undecided`: an upper bound of the feasible volume.
    pub outer: f64,
    /// `undecided / total`.
    pub undecided_share: f64,
}

impl Volumes {
    /// The volumes of `leaves`, the bisection of `root`: measured over the axes on
    /// which `root` has a width (an area for a flat extent, a length for a line).
    pub fn of(leaves: &[Leaf], root: &Region) -> Volumes {
        let axes: Vec<usize> = (0..3).filter(|&a| root.hi[a] > root.lo[a]).collect();
        let measure = |r: &Region| -> f64 { axes.iter().map(|&a| r.hi[a] - r.lo[a]).product() };
        let mut v = Volumes::default();
        for l in leaves {
            let vol = measure(&l.region);
            v.total += vol;
            match l.verdict {
                Verdict::In => v.inner += vol,
                Verdict::Out(_) => v.out += vol,
                Verdict::Undecided => v.undecided += vol,
            }
        }
        v.outer = v.inner + v.undecided;
        v.undecided_share = if v.total > 0.0 {
            v.undecided / v.total
        } else {
            0.0
        };
        v
    }
}

#[cfg(test)]
mod tests;
