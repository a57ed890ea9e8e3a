use super::*;
use nalgebra::DMatrix;

/// SplitMix64: a small seeded generator for test inputs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vector(&mut self, n: usize, r: f64) -> [f64; MAX_DIMENSION] {
        let mut v = [0.0; MAX_DIMENSION];
        v.iter_mut().take(n).for_each(|x| *x = self.range(-r, r));
        v
    }
}

/// The 2^m vertices `sum_i w_i t_i`, `t_i in {lo, hi}`, of the zonotope.
fn vertices(n: usize, cols: &[[f64; MAX_DIMENSION]], lo: f64, hi: f64) -> Vec<Vec<f64>> {
    (0..1usize << cols.len())
        .map(|bits| {
            let mut v = vec![0.0; n];
            for (i, w) in cols.iter().enumerate() {
                let t = if bits >> i & 1 == 1 { hi } else { lo };
                for a in 0..n {
                    v[a] += t * w[a];
                }
            }
            v
        })
        .collect()
}

/// `max_v c.(v - w)` over the vertices: the support function of the hull, by brute force.
fn support(vs: &[Vec<f64>], c: &[f64], w: &[f64]) -> f64 {
    vs.iter()
        .map(|v| {
            v.iter()
                .zip(c)
                .zip(w)
                .map(|((v, c), w)| c * (v - w))
                .sum::<f64>()
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// In 3 dimensions, the facets of the hull of the 2^m vertices found without the
/// zonotope's structure: the plane through every triple of vertices that has all
/// vertices on one side.
fn hull_facets_3d(vs: &[Vec<f64>]) -> Vec<([f64; 3], f64)> {
    let mut facets: Vec<([f64; 3], f64)> = Vec::new();
    let scale = vs
        .iter()
        .flat_map(|v| v.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    for a in 0..vs.len() {
        for b in a + 1..vs.len() {
            for c in b + 1..vs.len() {
                let (p, q, r) = (&vs[a], &vs[b], &vs[c]);
                let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
                let mut nrm = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let len = (nrm[0].powi(2) + nrm[1].powi(2) + nrm[2].powi(2)).sqrt();
                if len <= 1e-9 * scale * scale {
                    continue;
                }
                nrm.iter_mut().for_each(|x| *x /= len);
                let d = nrm[0] * p[0] + nrm[1] * p[1] + nrm[2] * p[2];
                let side = |s: f64| {
                    vs.iter().all(|x| {
                        s * (nrm[0] * x[0] + nrm[1] * x[1] + nrm[2] * x[2] - d) <= 1e-9 * scale
                    })
                };
                if side(1.0) {
                    facets.push((nrm, d));
                } else if side(-1.0) {
                    facets.push(([-nrm[0], -nrm[1], -nrm[2]], -d));
                }
            }
        }
    }
    facets
}

#[test]
fn agrees_with_the_facets_of_the_vertex_hull_in_3d() {
    let mut rng = Rng(3);
    for trial in 0..40 {
        let m = 3 + trial % 5; // 3..=7 generators, up to 128 vertices
        let cols: Vec<_> = (0..m).map(|_| rng.vector(3, 1.0)).collect();
        let (lo, hi) = (rng.range(0.0, 2.0), rng.range(3.0, 10.0));
        let vs = vertices(3, &cols, lo, hi);
        let facets = hull_facets_3d(&vs);
        assert!(facets.len() >= 6, "{trial}: {} facets", facets.len());
        let scale: f64 = cols.iter().map(|w| norm(&w[..3])).sum::<f64>() * hi;
        for _ in 0..20 {
            // Wrenches around the zonotope: inside, near the boundary and outside.
            let mut w = [0.0; MAX_DIMENSION];
            let v = &vs[(rng.next() * vs.len() as f64) as usize];
            let centre: Vec<f64> = (0..3)
                .map(|a| cols.iter().map(|c| c[a]).sum::<f64>() * 0.5 * (lo + hi))
                .collect();
            let s = rng.range(0.0, 1.4);
            for a in 0..3 {
                w[a] = centre[a] + s * (v[a] - centre[a]) + rng.range(-0.1, 0.1);
            }
            let expected = facets
                .iter()
                .map(|(nrm, d)| d - (nrm[0] * w[0] + nrm[1] * w[1] + nrm[2] * w[2]))
                .fold(f64::INFINITY, f64::min);
            let got = hyperplane_margin(3, &cols, lo, hi, &[w]).unwrap();
            assert!(
                (got.value - expected).abs() <= 1e-9 * scale,
                "trial {trial}, m {m}: margin {} against the hull's {expected}",
                got.value
            );
        }
    }
}

/// Six cables in six dimensions: `Z` is a parallelotope, `t = W^-1 w`, and the distance
/// to the facet `t_i = hi` is `(hi - t_i) / |row i of W^-1|`.
#[test]
fn agrees_with_the_inverse_on_a_parallelotope() {
    let mut rng = Rng(6);
    for trial in 0..200 {
        let cols: Vec<_> = (0..6).map(|_| rng.vector(6, 1.0)).collect();
        let w_mat = DMatrix::from_fn(6, 6, |r, c| cols[c][r]);
        let inv = w_mat.clone().try_inverse().unwrap();
        let (lo, hi) = (rng.range(0.0, 1.0), rng.range(2.0, 5.0));
        let t_mid = 0.5 * (lo + hi);
        let w: Vec<f64> = (0..6)
            .map(|r| {
                (0..6)
                    .map(|c| cols[c][r] * (t_mid + rng.range(-3.0, 3.0)))
                    .sum()
            })
            .collect();
        let wv = nalgebra::DVector::from_vec(w.clone());
        let t = &inv * &wv;
        let mut expected = f64::INFINITY;
        for i in 0..6 {
            let g = inv.row(i).norm();
            expected = expected.min((hi - t[i]) / g).min((t[i] - lo) / g);
        }
        let mut wa = [0.0; MAX_DIMENSION];
        wa.copy_from_slice(&w);
        let got = hyperplane_margin(6, &cols, lo, hi, &[wa]).unwrap();
        let scale: f64 = cols.iter().map(|w| norm(w)).sum::<f64>() * hi;
        assert!(
            (got.value - expected).abs() <= 1e-8 * scale,
            "trial {trial}: {} against {expected}",
            got.value
        );
    }
}

/// Seven and eight cables in six dimensions: the facet the margin names supports the
/// hull of the 2^m vertices at the margin's distance, and inside no direction comes
/// closer (the margin is the inradius around the wrench).
#[test]
fn names_a_supporting_facet_of_the_vertex_hull_in_6d() {
    let mut rng = Rng(8);
    let mut inside = 0;
    let mut outside = 0;
    for trial in 0..60 {
        let m = 7 + trial % 2;
        let cols: Vec<_> = (0..m).map(|_| rng.vector(6, 1.0)).collect();
        let (lo, hi) = (0.0, rng.range(1.0, 4.0));
        let vs = vertices(6, &cols, lo, hi);
        let scale: f64 = cols.iter().map(|w| norm(w)).sum::<f64>() * hi;
        for _ in 0..10 {
            let w: [f64; MAX_DIMENSION] = {
                let mut w = [0.0; MAX_DIMENSION];
                for a in 0..6 {
                    w[a] = cols.iter().map(|c| c[a]).sum::<f64>() * 0.5 * hi
                        + rng.range(-0.4, 0.4) * hi;
                }
                w
            };
            let got = hyperplane_margin(6, &cols, lo, hi, &[w]).unwrap();
            let h = support(&vs, &got.normal[..6], &w[..6]);
            assert!(
                (h - got.value).abs() <= 1e-9 * scale,
                "trial {trial}: the named facet is at {h}, the margin {}",
                got.value
            );
            if got.value > 0.0 {
                inside += 1;
                for _ in 0..200 {
                    let mut c = rng.vector(6, 1.0);
                    let len = norm(&c);
                    c.iter_mut().for_each(|x| *x /= len);
                    let hc = support(&vs, &c[..6], &w[..6]);
                    assert!(hc >= got.value - 1e-9 * scale, "{hc} < {}", got.value);
                }
            } else if got.value < 0.0 {
                // Every vertex lies behind the facet: w is outside the hull.
                outside += 1;
            }
        }
    }
    assert!(
        inside > 20 && outside > 20,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn several_wrenches_take_the_smallest() {
    let mut rng = Rng(11);
    let cols: Vec<_> = (0..8).map(|_| rng.vector(6, 1.0)).collect();
    let ws: Vec<_> = (0..5).map(|_| rng.vector(6, 2.0)).collect();
    let all = hyperplane_margin(6, &cols, 0.0, 3.0, &ws).unwrap();
    let each: Vec<f64> = ws
        .iter()
        .map(|w| hyperplane_margin(6, &cols, 0.0, 3.0, &[*w]).unwrap().value)
        .collect();
    let min = each.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(all.value, min);
    assert_eq!(each[all.wrench], min);
}

#[test]
fn a_flat_wrench_set_has_no_margin() {
    // Eight columns with no moment about z: W has rank 5.
    let mut rng = Rng(12);
    let cols: Vec<_> = (0..8)
        .map(|_| {
            let mut v = rng.vector(6, 1.0);
            v[5] = 0.0;
            v
        })
        .collect();
    assert_eq!(
        hyperplane_margin(6, &cols, 0.0, 1.0, &[[0.0; 6]]),
        Err(MarginError::RankDeficient)
    );
    // Rank 4: no five columns are independent.
    let cols: Vec<_> = cols
        .into_iter()
        .map(|mut v| {
            v[4] = 0.0;
            v
        })
        .collect();
    assert_eq!(
        hyperplane_margin(6, &cols, 0.0, 1.0, &[[0.0; 6]]),
        Err(MarginError::RankDeficient)
    );
}

/// A point mass on four cables in a plane (2 dimensions): the square of side 2 and
/// centre 0 spanned by `+-x` and `+-y` cables of tensions in [0, 1]... shifted: the
/// zonotope of (1,0),(-1,0),(0,1),(0,-1) over [0, 1] is the square [-1, 1]^2.
#[test]
fn analytic_square_in_the_plane() {
    let mut cols = vec![[0.0; MAX_DIMENSION]; 4];
    cols[0][0] = 1.0;
    cols[1][0] = -1.0;
    cols[2][1] = 1.0;
    cols[3][1] = -1.0;
    let at = |x: f64, y: f64| {
        let mut w = [0.0; MAX_DIMENSION];
        w[0] = x;
        w[1] = y;
        hyperplane_margin(2, &cols, 0.0, 1.0, &[w]).unwrap().value
    };
    assert_eq!(at(0.0, 0.0), 1.0);
    assert!((at(0.5, -0.25) - 0.5).abs() < 1e-15);
    assert!((at(1.5, 0.0) + 0.5).abs() < 1e-15);
    // Exactly on the boundary: 0 (and within rounding of it).
    assert_eq!(at(1.0, 0.3), 0.0);
    assert_eq!(at(1.0 + 1e-12, 0.3), 0.0);
}

#[test]
fn wrench_closure_needs_cables_pulling_every_way() {
    // Seven columns around the origin with a positive null vector: closure.
    let mut rng = Rng(21);
    let mut cols: Vec<_> = (0..6).map(|_| rng.vector(6, 1.0)).collect();
    let mut last = [0.0; MAX_DIMENSION];
    for c in &cols {
        for a in 0..6 {
            last[a] -= c[a];
        }
    }
    cols.push(last);
    let w_mat = DMatrix::from_fn(6, 7, |r, c| cols[c][r]);
    let mut e = MarginEvaluator::default();
    assert!(wrench_closure_margin(&w_mat, 1.0, &mut e).unwrap().value > 0.0);
    let settings = crate::distribution::SolverSettings::default();
    assert_eq!(
        wrench_closure(&w_mat, 1.0, &settings, &mut e),
        Closure::Closed
    );
    let w6 = w_mat.columns(0, 6).into_owned();
    assert_eq!(wrench_closure(&w6, 1.0, &settings, &mut e), Closure::Open);
    // Rank 5: the sixth row zero.
    let mut flat = w_mat.clone();
    flat.row_mut(5).fill(0.0);
    assert_eq!(
        wrench_closure(&flat, 1.0, &settings, &mut e),
        Closure::RankDeficient
    );
    // Without the seventh cable nothing pulls against the sum of the others: the
    // certificate y has y.w_i <= 0 for every cable.
    let w6 = w_mat.columns(0, 6).into_owned();
    let m = wrench_closure_margin(&w6, 1.0, &mut e).unwrap();
    assert_eq!(m.value, 0.0);
    for c in 0..6 {
        let d: f64 = (0..6).map(|r| m.normal[r] * w6[(r, c)]).sum();
        assert!(d <= 1e-12, "{d}");
    }
}

#[test]
fn the_moment_scale_divides_the_moment_rows() {
    let mut rng = Rng(31);
    let cols: Vec<_> = (0..8).map(|_| rng.vector(6, 1.0)).collect();
    let w_mat = DMatrix::from_fn(6, 8, |r, c| cols[c][r]);
    let w = Vector6::new(0.1, 0.2, 0.3, 0.05, -0.05, 0.02);
    let limits = TensionLimits { min: 0.0, max: 2.0 };
    let mut e = MarginEvaluator::default();
    let scaled = e.margin(&w_mat, &limits, 0.5, &[w]).unwrap();
    let by_hand_cols: Vec<_> = cols
        .iter()
        .map(|c| {
            let mut v = *c;
            v[3..].iter_mut().for_each(|x| *x /= 0.5);
            v
        })
        .collect();
    let mut wv: [f64; 6] = w.into();
    wv[3..].iter_mut().for_each(|x| *x /= 0.5);
    let expected = hyperplane_margin(6, &by_hand_cols, 0.0, 2.0, &[wv]).unwrap();
    assert_eq!(scaled.value, expected.value);
    assert_ne!(
        scaled.value,
        e.margin(&w_mat, &limits, 1.0, &[w]).unwrap().value
    );
}

#[test]
fn tension_factor_is_min_over_max() {
    assert_eq!(tension_factor(&[2.0, 4.0, 8.0]), Some(0.25));
    assert_eq!(tension_factor(&[3.0, 3.0]), Some(1.0));
    assert_eq!(tension_factor(&[0.0, 0.0]), None);
    assert_eq!(tension_factor(&[]), None);
}

#[test]
fn combinations_in_order() {
    let mut idx = vec![0, 1, 2];
    let mut count = 1;
    while next_combination(&mut idx, 6) {
        count += 1;
        assert!(idx.windows(2).all(|p| p[0] < p[1]) && idx[2] < 6);
    }
    assert_eq!(count, 20);
}
