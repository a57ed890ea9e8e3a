use super::*;
use crate::config::Config;
use crate::distribution::{Outcome, SolverSettings, TensionDistributor};
use crate::kinematics::{structure_matrix, Pose};
use nalgebra::{DVector, Rotation3, SymmetricEigen, Vector3};

fn paper() -> Config {
    Config::load("configs/paper.toml".as_ref(), &[]).unwrap()
}

fn matrix_at(config: &Config, position: Vector3<f64>, rotation: Rotation3<f64>) -> DMatrix<f64> {
    let mut w = DMatrix::zeros(6, config.cable_count());
    let mut g = Vec::new();
    let pose = Pose { position, rotation };
    structure_matrix(&config.routes, &pose, &mut w, &mut g).unwrap();
    w
}

fn run(
    method: Distribution,
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: TensionLimits,
    reference: Option<f64>,
) -> std::result::Result<Vec<f64>, String> {
    let n = w_mat.ncols();
    let mut d = TensionDistributor::new(n, limits, SolverSettings::default());
    let mut t = vec![0.0; n];
    let out = d.solve(w_mat, w, &mut t).outcome;
    assert_eq!(out, Outcome::Feasible, "the cases tested have tensions");
    let mut r = Redistributor::new(method, n, limits, reference, 1e-6);
    r.distribute(w_mat, w, &mut t).map(|()| t)
}

// --- An analytic case: W = [I | 2 I] (cable i and cable i + 6 share wrench row i) ---

/// `W = [I | 2 I]`, limits [0, 10] N, and the wrench with row 1 at 29 and the rest at
/// 15: every method's answer is known in closed form, row by row (`t_i + 2 t_{i+6} =
/// w_i`).
fn pairs() -> (DMatrix<f64>, Vector6<f64>, TensionLimits) {
    let mut w_mat = DMatrix::zeros(6, 12);
    for i in 0..6 {
        w_mat[(i, i)] = 1.0;
        w_mat[(i, i + 6)] = 2.0;
    }
    let w = Vector6::new(29.0, 15.0, 15.0, 15.0, 15.0, 15.0);
    (
        w_mat,
        w,
        TensionLimits {
            min: 0.0,
            max: 10.0,
        },
    )
}

fn assert_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    for (j, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tol, "{what}, cable {}: {g} vs {w}", j + 1);
    }
}

/// `(t_row, t_pair)` on rows 1 and 2..6 as twelve tensions.
fn by_rows(first: (f64, f64), rest: (f64, f64)) -> Vec<f64> {
    let mut t = vec![rest.0; 6];
    t.extend(vec![rest.1; 6]);
    t[0] = first.0;
    t[6] = first.1;
    t
}

#[test]
fn closed_forms_follow_the_published_formulas_on_an_analytic_case() {
    let (w_mat, w, limits) = pairs();
    // Pott's closed form: t = t_m + W^+ (w - W t_m), W^+ = W^T / 5, t_m = 5:
    // row 1: 5 + (29 - 15) / 5 = 7.8 and 5 + 2 (29 - 15) / 5 = 10.6 > 10: rejected.
    let e = run(Distribution::ClosedForm, &w_mat, &w, limits, None).unwrap_err();
    assert!(e.contains("cable 7") && e.contains("10.6"), "{e}");
    // With the first row at 27: 7.4 and 9.8, within the bounds; rows at 15 give 5, 5.
    let mut w27 = w;
    w27[0] = 27.0;
    let t = run(Distribution::ClosedForm, &w_mat, &w27, limits, None).unwrap();
    assert_close(&t, &by_rows((7.4, 9.8), (5.0, 5.0)), 1e-12, "closed form");
    // The improved closed form fixes cable 7 at 10 N, and the closed form of the
    // others gives cable 1 the rest: 29 - 2 * 10 = 9 N.
    let t = run(Distribution::ImprovedClosedForm, &w_mat, &w, limits, None).unwrap();
    assert_close(
        &t,
        &by_rows((9.0, 10.0), (5.0, 5.0)),
        1e-12,
        "improved closed form",
    );
    // Puncture: t_p = W^+ w = (5.8, 11.6) on row 1, outside; its closed form is too,
    // so it finds nothing. With row 1 at 27: t_p = (5.4, 10.8), the closed form (7.4,
    // 9.8); the segment enters the box at s = 0.8 / 1.0: (7.0, 10.0).
    assert!(run(Distribution::Puncture, &w_mat, &w, limits, None).is_err());
    let t = run(Distribution::Puncture, &w_mat, &w27, limits, None).unwrap();
    // Rows at 15: t_p = (3, 6) is inside the box but the point must be one point of
    // one segment: s = 0.8 everywhere, (3 + 0.8 * 2, 6 - 0.8 * 1) = (4.6, 5.2).
    assert_close(&t, &by_rows((7.0, 10.0), (4.6, 5.2)), 1e-12, "puncture");
}

#[test]
fn optimal_methods_give_the_analytic_optima() {
    let (w_mat, w, limits) = pairs();
    // min_max: row 1 split t1 = t7 = 29 / 3; the others cannot push the largest
    // tension above that, so only the largest is fixed.
    let t = run(Distribution::MinMax, &w_mat, &w, limits, None).unwrap();
    let max = t.iter().copied().fold(f64::MIN, f64::max);
    assert!((max - 29.0 / 3.0).abs() < 1e-6, "min_max: {max}");
    // min_sum: each row puts what it can on its doubled cable: (9, 10), (0, 7.5).
    let t = run(Distribution::MinSum, &w_mat, &w, limits, None).unwrap();
    assert_close(&t, &by_rows((9.0, 10.0), (0.0, 7.5)), 1e-6, "min_sum");
    // min_norm and Dykstra: row 1's nearest point to the origin (5.8, 11.6) clipped
    // to (9, 10); the others (3, 6).
    let want = by_rows((9.0, 10.0), (3.0, 6.0));
    let t = run(Distribution::MinNorm, &w_mat, &w, limits, None).unwrap();
    assert_close(&t, &want, 1e-9, "min_norm");
    let t = run(Distribution::Dykstra, &w_mat, &w, limits, None).unwrap();
    assert_close(&t, &want, 1e-4, "dykstra");
    // weighted, t_ref = 5: row 1 t - 5 = k (1, 2) with 5 k = 14: (7.8, 10.6), clipped
    // to (9, 10); the others k = 0: (5, 5). With t_ref = 0 it is min_norm.
    let t = run(Distribution::Weighted, &w_mat, &w, limits, None).unwrap();
    assert_close(&t, &by_rows((9.0, 10.0), (5.0, 5.0)), 1e-9, "weighted");
    let t = run(Distribution::Weighted, &w_mat, &w, limits, Some(0.0)).unwrap();
    assert_close(&t, &want, 1e-9, "weighted about 0");
}

// --- The paper robot: each optimum against a brute force in the null space ---

/// `W^+ w` and an orthonormal basis of the null space of `W` (6 x n of full rank).
fn null_space(w_mat: &DMatrix<f64>, w: &Vector6<f64>) -> (DVector<f64>, DMatrix<f64>) {
    let gram = w_mat * w_mat.transpose();
    let tp = w_mat.transpose()
        * gram
            .cholesky()
            .unwrap()
            .solve(&DVector::from_column_slice(w.as_slice()));
    let e = SymmetricEigen::new(w_mat.transpose() * w_mat);
    let n = w_mat.ncols();
    let cols: Vec<DVector<f64>> = (0..n)
        .filter(|&j| e.eigenvalues[j].abs() < 1e-9 * e.eigenvalues.amax())
        .map(|j| e.eigenvectors.column(j).into_owned())
        .collect();
    assert_eq!(cols.len(), n - 6);
    (tp, DMatrix::from_columns(&cols))
}

/// The smallest `c . y` over `{y : G y <= h}` in `k` dimensions by enumerating every
/// vertex (every `k` constraints active); `None` if no vertex is feasible.
fn lp_by_vertices(g: &DMatrix<f64>, h: &DVector<f64>, c: &DVector<f64>) -> Option<f64> {
    let (m, k) = g.shape();
    let mut best: Option<f64> = None;
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        let a = DMatrix::from_rows(
            &idx.iter()
                .map(|&i| g.row(i).into_owned())
                .collect::<Vec<_>>(),
        );
        let b = DVector::from_iterator(k, idx.iter().map(|&i| h[i]));
        if let Some(y) = a.clone().lu().solve(&b) {
            if a.determinant().abs() > 1e-12 && (g * &y - h).max() <= 1e-9 * (1.0 + h.amax()) {
                let v = c.dot(&y);
                best = Some(best.map_or(v, |b: f64| b.min(v)));
            }
        }
        // Next k-subset of 0..m.
        let mut i = k;
        loop {
            if i == 0 {
                return best;
            }
            i -= 1;
            if idx[i] < m - k + i {
                idx[i] += 1;
                for j in i + 1..k {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

/// The rows `N z <= t_max - t_p` and `-N z <= t_p - t_min`.
fn box_rows(
    tp: &DVector<f64>,
    nb: &DMatrix<f64>,
    l: &TensionLimits,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = tp.len();
    let g = DMatrix::from_fn(2 * n, nb.ncols(), |i, j| {
        if i < n {
            nb[(i, j)]
        } else {
            -nb[(i - n, j)]
        }
    });
    let h = DVector::from_fn(2 * n, |i, _| {
        if i < n {
            l.max - tp[i]
        } else {
            tp[i - n] - l.min
        }
    });
    (g, h)
}

/// The point of the polygon `{z : G z <= h}` (two dimensions) nearest `p`: the point
/// itself, its projections on every edge's line, every vertex, the nearest feasible.
fn nearest_in_polygon(g: &DMatrix<f64>, h: &DVector<f64>, p: &DVector<f64>) -> DVector<f64> {
    let tol = 1e-9 * (1.0 + h.amax());
    let feasible = |z: &DVector<f64>| (g * z - h).max() <= tol;
    let mut cands = vec![p.clone()];
    let m = g.nrows();
    for i in 0..m {
        let a = g.row(i).transpose();
        cands.push(p - &a * ((a.dot(p) - h[i]) / a.norm_squared()));
        for j in i + 1..m {
            let a2 = DMatrix::from_rows(&[g.row(i).into_owned(), g.row(j).into_owned()]);
            if a2.determinant().abs() > 1e-12 {
                if let Some(z) = a2.lu().solve(&DVector::from_vec(vec![h[i], h[j]])) {
                    cands.push(z);
                }
            }
        }
    }
    cands
        .into_iter()
        .filter(feasible)
        .min_by(|a, b| (a - p).norm().total_cmp(&(b - p).norm()))
        .unwrap()
}

/// Positions spread over the paper grid and a few accelerations, where tensions exist.
fn paper_cases(config: &Config) -> Vec<(DMatrix<f64>, Vector6<f64>)> {
    let mut out = Vec::new();
    let accels = [[0.0, 0.0, 0.0], [3.0, -2.0, 1.0], [-4.0, 1.0, 6.0]];
    for (k, a) in accels.iter().enumerate() {
        for i in 0..12 {
            let f = i as f64 / 11.0;
            let p = Vector3::new(
                -0.25 + 0.5 * f,
                0.2 * (3.0 * f + k as f64).sin(),
                0.15 + 0.5 * (1.0 - f),
            );
            let w_mat = matrix_at(config, p, Rotation3::identity());
            let w = Vector6::new(a[0], a[1], a[2] + 9.81, 0.0, 0.0, 0.0);
            let mut d = TensionDistributor::new(8, config.limits, SolverSettings::default());
            let mut t = vec![0.0; 8];
            if d.solve(&w_mat, &w, &mut t).outcome == Outcome::Feasible {
                out.push((w_mat, w));
            }
        }
    }
    out
}

#[test]
fn optimal_methods_match_a_brute_force_on_the_paper_robot() {
    let config = paper();
    let l = config.limits;
    let cases = paper_cases(&config);
    assert!(cases.len() >= 25, "{} cases", cases.len());
    for (w_mat, w) in &cases {
        let (tp, nb) = null_space(w_mat, w);
        let (g, h) = box_rows(&tp, &nb, &l);
        let ones = DVector::from_element(8, 1.0);
        // min_sum: sum t = sum t_p + (N^T 1) . z.
        let best = lp_by_vertices(&g, &h, &(nb.transpose() * &ones)).unwrap() + tp.sum();
        let t = run(Distribution::MinSum, w_mat, w, l, None).unwrap();
        let sum: f64 = t.iter().sum();
        assert!(
            (sum - best).abs() < 1e-6 * best.max(1.0),
            "min_sum {sum} vs {best}"
        );
        // min_max: y = (z, tau), N z - tau <= -t_p.
        let mut g3 = DMatrix::zeros(24, 3);
        let mut h3 = DVector::zeros(24);
        for i in 0..16 {
            g3.set_row(
                i,
                &nalgebra::RowDVector::from_vec(vec![g[(i, 0)], g[(i, 1)], 0.0]),
            );
            h3[i] = h[i];
        }
        for i in 0..8 {
            g3.set_row(
                16 + i,
                &nalgebra::RowDVector::from_vec(vec![nb[(i, 0)], nb[(i, 1)], -1.0]),
            );
            h3[16 + i] = -tp[i];
        }
        let best_max = lp_by_vertices(&g3, &h3, &DVector::from_vec(vec![0.0, 0.0, 1.0])).unwrap();
        let t = run(Distribution::MinMax, w_mat, w, l, None).unwrap();
        let max = t.iter().copied().fold(f64::MIN, f64::max);
        assert!(
            (max - best_max).abs() < 1e-6 * best_max.max(1.0),
            "min_max {max} vs {best_max}"
        );
        // weighted about t_ref: the polygon's point nearest N^T t_ref 1.
        for r in [None, Some(1.5)] {
            let tref = r.unwrap_or(0.5 * (l.min + l.max));
            let z = nearest_in_polygon(&g, &h, &(nb.transpose() * &ones * tref));
            let want = &tp + &nb * z;
            let t = run(Distribution::Weighted, w_mat, w, l, r).unwrap();
            assert_close(&t, want.as_slice(), 1e-6 * want.amax().max(1.0), "weighted");
        }
        // Across the methods: min_max's largest and min_sum's sum beat min_norm's;
        // Dykstra converges on min_norm's tensions (the point nearest the origin).
        let norm = run(Distribution::MinNorm, w_mat, w, l, None).unwrap();
        let norm_max = norm.iter().copied().fold(f64::MIN, f64::max);
        assert!(max <= norm_max + 1e-9 * norm_max, "{max} > {norm_max}");
        assert!(sum <= norm.iter().sum::<f64>() + 1e-9 * sum);
        let d = run(Distribution::Dykstra, w_mat, w, l, None).unwrap();
        assert_close(&d, &norm, 1e-4 * norm_max, "dykstra");
    }
}

/// Where a closed form answers, its tensions are the formula's: they balance the
/// wrench and differ from the mid-range by a vector of the row space of `W`; where it
/// does not, the formula's tensions do leave the bounds.
#[test]
fn closed_form_answers_or_fails_by_its_formula_on_the_paper_robot() {
    let config = paper();
    let mut l = config.limits;
    // NB: with the paper's 4000 N range the mid-range is far from any bound; a 10 N
    // range makes the closed form fail at some cases and answer at others.
    l.max = 10.0;
    let (mut answered, mut failed) = (0, 0);
    for (w_mat, w) in paper_cases(&config) {
        let mut d = TensionDistributor::new(8, l, SolverSettings::default());
        let mut t0 = vec![0.0; 8];
        if d.solve(&w_mat, &w, &mut t0).outcome != Outcome::Feasible {
            continue;
        }
        let (tp, nb) = null_space(&w_mat, &w);
        let mid = DVector::from_element(8, 0.5 * (l.min + l.max));
        // t = t_m + W^+ (w - W t_m) = t_p + (I - W^+ W) t_m = t_p + N N^T t_m.
        let formula = &tp + &nb * (nb.transpose() * &mid);
        let mut r = Redistributor::new(Distribution::ClosedForm, 8, l, None, 1e-6);
        match r.distribute(&w_mat, &w, &mut t0) {
            Ok(()) => {
                answered += 1;
                assert_close(&t0, formula.as_slice(), 1e-9, "closed form");
            }
            Err(_) => {
                failed += 1;
                assert!(formula
                    .iter()
                    .any(|&x| x < l.min - 1e-9 || x > l.max + 1e-9));
            }
        }
    }
    assert!(
        answered > 0 && failed > 0,
        "{answered} answered, {failed} failed"
    );
}
