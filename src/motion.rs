//! Motion patterns: which rows of the structure matrix and the required wrench a robot
//! must balance. A 6-DOF platform balances all six; a point mass (3T) only the force;
//! a planar robot in the x-z plane (gravity in that plane) the forces along x and z
//! (2T) and, for a planar rigid body, the moment about y (1R2T). The rows left out are
//! neither balanced nor required, and the platform stiffness is that of the kept
//! coordinates.

use nalgebra::{Matrix6, Vector6};

/// The motion pattern of the platform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MotionPattern {
    /// Three translations and three rotations: every row.
    #[default]
    SixD,
    /// Three translations (a point mass): the force rows.
    ThreeT,
    /// Two translations in the x-z plane: the forces along x and z.
    TwoT,
    /// Two translations in the x-z plane and the rotation about y.
    OneRTwoT,
}

impl MotionPattern {
    /// Every pattern, in the order of the documentation.
    pub const ALL: [MotionPattern; 4] = [
        MotionPattern::SixD,
        MotionPattern::ThreeT,
        MotionPattern::TwoT,
        MotionPattern::OneRTwoT,
    ];

    /// The name used in config files.
    pub fn name(self) -> &'static str {
        match self {
            MotionPattern::SixD => "6D",
            MotionPattern::ThreeT => "3T",
            MotionPattern::TwoT => "2T",
            MotionPattern::OneRTwoT => "1R2T",
        }
    }

    /// The pattern named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The rows of the wrench `(fx, fy, fz, mx, my, mz)` the cables must balance.
    pub fn rows(self) -> &'static [usize] {
        match self {
            MotionPattern::SixD => &[0, 1, 2, 3, 4, 5],
            MotionPattern::ThreeT => &[0, 1, 2],
            MotionPattern::TwoT => &[0, 2],
            MotionPattern::OneRTwoT => &[0, 2, 4],
        }
    }

    /// Whether the robot lies in the x-z plane.
    pub fn is_planar(self) -> bool {
        matches!(self, MotionPattern::TwoT | MotionPattern::OneRTwoT)
    }

    /// Whether row (and pose coordinate) `r` of `(x, y, z, rx, ry, rz)` is kept.
    fn keeps(self, r: usize) -> bool {
        self.rows().contains(&r)
    }

    /// The platform stiffness `k` (6x6) reduced to the pose coordinates the pattern
    /// keeps (the same indices as [`Self::rows`]: a force row and its translation, a
    /// moment row and its rotation): the kept block stays, and each coordinate left
    /// out is decoupled with a diagonal entry above every eigenvalue of the kept
    /// block (`1 + 2 |K_kept|_F`, the Frobenius norm bounding them). Then the smallest
    /// eigenvalue of the symmetric part, its eigenvector (0 in the coordinates left
    /// out) and `K^-1 w` for a `w` that is 0 there ([`Self::restrict_wrench`]) are
    /// those of the kept block, as the motion allows no other displacement. A no-op
    /// under [`MotionPattern::SixD`]; non-finite entries stay non-finite.
    pub fn restrict_stiffness(self, k: &mut Matrix6<f64>) {
        if self == MotionPattern::SixD {
            return;
        }
        let mut norm2 = 0.0;
        for &r in self.rows() {
            for &c in self.rows() {
                norm2 += k[(r, c)] * k[(r, c)];
            }
        }
        let stiff = 1.0 + 2.0 * norm2.sqrt();
        for r in 0..6 {
            if self.keeps(r) {
                continue;
            }
            for c in 0..6 {
                k[(r, c)] = 0.0;
                k[(c, r)] = 0.0;
            }
            k[(r, r)] = stiff;
        }
    }

    /// `w` with the rows the pattern leaves out set to 0: the wrench a reduced
    /// stiffness ([`Self::restrict_stiffness`]) is loaded with.
    pub fn restrict_wrench(self, w: &Vector6<f64>) -> Vector6<f64> {
        let mut out = *w;
        for r in 0..6 {
            if !self.keeps(r) {
                out[r] = 0.0;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_rows_are_increasing_subsets() {
        for m in MotionPattern::ALL {
            assert_eq!(MotionPattern::from_name(m.name()), Some(m));
            assert!(m.rows().windows(2).all(|w| w[0] < w[1]));
            assert!(m.rows().iter().all(|&r| r < 6));
        }
        assert_eq!(MotionPattern::default(), MotionPattern::SixD);
        assert_eq!(MotionPattern::from_name("6d"), None);
    }

    /// A dense symmetric K reduced to the kept coordinates has the smallest eigenvalue
    /// of its kept block, computed here by the characteristic polynomial of the block
    /// (2x2) or by power iteration on `s I - K` (3x3), and `K^-1 w` solves the block.
    #[test]
    fn a_reduced_stiffness_is_its_kept_block() {
        // NB: symmetric positive definite, every entry coupled.
        let mut k = Matrix6::<f64>::from_fn(|r, c| 1.0 / (1.0 + r as f64 + c as f64));
        k += Matrix6::identity() * 0.5;
        let w = Vector6::new(1.0, -2.0, 3.0, -4.0, 5.0, -6.0);
        for m in [
            MotionPattern::TwoT,
            MotionPattern::ThreeT,
            MotionPattern::OneRTwoT,
        ] {
            let rows = m.rows();
            let mut kr = k;
            m.restrict_stiffness(&mut kr);
            let eig = nalgebra::SymmetricEigen::new(kr);
            let (i, &lmin) = eig
                .eigenvalues
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            // The block's smallest eigenvalue by an independent method.
            let n = rows.len();
            let block = nalgebra::DMatrix::from_fn(n, n, |a, b| k[(rows[a], rows[b])]);
            let want = if n == 2 {
                let (a, b, d) = (block[(0, 0)], block[(0, 1)], block[(1, 1)]);
                0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
            } else {
                let s = 10.0;
                let shifted = nalgebra::DMatrix::identity(n, n) * s - &block;
                let mut v = nalgebra::DVector::from_element(n, 1.0);
                for _ in 0..2000 {
                    v = &shifted * &v;
                    v /= v.norm();
                }
                s - (v.transpose() * &shifted * &v)[(0, 0)]
            };
            assert!((lmin - want).abs() < 1e-9, "{m:?}: {lmin} against {want}");
            let v = eig.eigenvectors.column(i);
            for r in 0..6 {
                if !rows.contains(&r) {
                    assert!(v[r].abs() < 1e-12, "{m:?}: row {r} of {v}");
                }
            }
            let wr = m.restrict_wrench(&w);
            let dx = kr.lu().solve(&wr).unwrap();
            let wb = nalgebra::DVector::from_fn(n, |a, _| w[rows[a]]);
            let xb = block.lu().solve(&wb).unwrap();
            for r in 0..6 {
                let want = rows.iter().position(|&q| q == r).map_or(0.0, |a| xb[a]);
                assert!((dx[r] - want).abs() < 1e-12, "{m:?}: {dx} against {xb}");
            }
        }
        let mut same = k;
        MotionPattern::SixD.restrict_stiffness(&mut same);
        assert_eq!(same, k);
    }
}

#[cfg(test)]
mod analytic {
    //! Point masses and a bar held by cables in the x-z plane, whose tensions follow by
    //! hand from the balance of the kept rows.
    use crate::config::Config;
    use crate::workspace::{Analysis, PointStatus};

    const G: f64 = 9.81;

    /// A robot of `cables` (pulley x, z; anchor x), its platform of 2 kg with centre of
    /// mass at `com_x`, under `motion`.
    fn planar(motion: &str, tension_min: f64, cables: &[(f64, f64, f64)], com_x: f64) -> Config {
        let mut src = format!(
            "gravity = [0.0, 0.0, -9.81]\n[platform]\nmass = 2.0\ninertia = [0.01, 0.01, 0.01]\n\
             com = [{com_x:?}, 0.0, 0.0]\nmotion = \"{motion}\"\n[cable]\ndiameter = 0.004\n\
             tension_min = {tension_min:?}\ntension_max = 1000.0\n"
        );
        for (i, (px, pz, ax)) in cables.iter().enumerate() {
            src.push_str(&format!(
                "[[cables]]\nname = \"C{i}\"\npulley = [{px:?}, 0.0, {pz:?}]\nanchor = [{ax:?}, 0.0, 0.0]\n"
            ));
        }
        src.push_str("[solver]\nmethod = \"nullspace\"\n");
        Config::from_str_with_sets(&src, "planar.toml", &[]).unwrap()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    /// Two cables up to (+-1, 1), one down to (0, -1), at the origin: the horizontal
    /// balance makes the upper two equal, `sqrt(2) t_u = m g + t_b`, and the smallest
    /// norm puts the lower cable at `t_min`.
    #[test]
    fn three_cables_in_a_plane_hold_a_point_mass_as_by_hand() {
        for tmin in [0.0, 10.0] {
            let config = planar(
                "2T",
                tmin,
                &[(-1.0, 1.0, 0.0), (1.0, 1.0, 0.0), (0.0, -1.0, 0.0)],
                0.0,
            );
            let rec = Analysis::new(&config).evaluator().evaluate([0.0; 3]);
            assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
            let up = (2.0 * G + tmin) / 2f64.sqrt();
            assert!(
                close(rec.tensions[0], up) && close(rec.tensions[1], up),
                "{:?}",
                rec.tensions
            );
            assert!(close(rec.tensions[2], tmin), "{:?}", rec.tensions);
            assert_eq!(rec.recoveries, [0; 4], "certified by the exact method");
        }
    }

    /// Four cables to (+-1, +-1): the lower two at `t_min`, the upper two at
    /// `m g / sqrt(2) + t_min`.
    #[test]
    fn four_cables_in_a_plane_hold_a_point_mass_as_by_hand() {
        let corners = [
            (-1.0, 1.0, 0.0),
            (1.0, 1.0, 0.0),
            (-1.0, -1.0, 0.0),
            (1.0, -1.0, 0.0),
        ];
        for tmin in [0.0, 5.0] {
            let config = planar("2T", tmin, &corners, 0.0);
            let rec = Analysis::new(&config).evaluator().evaluate([0.0; 3]);
            assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
            let up = 2.0 * G / 2f64.sqrt() + tmin;
            let expected = [up, up, tmin, tmin];
            for (t, e) in rec.tensions.iter().zip(expected) {
                assert!(close(*t, e), "{:?} against {expected:?}", rec.tensions);
            }
        }
    }

    /// Two cables up to (+-1, 1) at (x, 0, z): a determinate 2 x 2 system, feasible
    /// exactly where both of its tensions are within [t_min, t_max] (here where the
    /// point lies below the pulleys and between them).
    #[test]
    fn two_cables_in_a_plane_are_feasible_where_the_two_by_two_solution_is() {
        let config = planar("2T", 1.0, &[(-1.0, 1.0, 0.0), (1.0, 1.0, 0.0)], 0.0);
        let analysis = Analysis::new(&config);
        let mut ev = analysis.evaluator();
        let (mut yes, mut no) = (0, 0);
        for i in -12..=12 {
            for j in -4..=9 {
                let (x, z) = (i as f64 * 0.1, j as f64 * 0.1);
                let (u1, u2) = ([-1.0 - x, 1.0 - z], [1.0 - x, 1.0 - z]);
                let (n1, n2) = (f64::hypot(u1[0], u1[1]), f64::hypot(u2[0], u2[1]));
                let (a, b, c, d) = (u1[0] / n1, u2[0] / n2, u1[1] / n1, u2[1] / n2);
                let det = a * d - b * c;
                let (t1, t2) = (-b * 2.0 * G / det, a * 2.0 * G / det);
                let rec = ev.evaluate([x, 0.0, z]);
                let inside = |t: f64| (1.0..=1000.0).contains(&t);
                let expect = inside(t1) && inside(t2);
                if (t1.min(t2) - 1.0).abs() < 1e-6 || (t1.max(t2) - 1000.0).abs() < 1e-6 {
                    continue; // on the boundary: either verdict is right
                }
                assert_eq!(
                    rec.status == PointStatus::Feasible,
                    expect,
                    "({x}, {z}): {t1} {t2}"
                );
                assert!(matches!(
                    rec.status,
                    PointStatus::Feasible | PointStatus::Infeasible
                ));
                if expect {
                    yes += 1;
                    assert!(close(rec.tensions[0], t1) && close(rec.tensions[1], t2));
                } else {
                    no += 1;
                }
            }
        }
        assert!(yes > 50 && no > 50, "{yes} feasible, {no} infeasible");
    }

    /// A bar with anchors at x = +-0.2, hung from (+-1, 1) and pulled down to (1, -1)
    /// from its right end: under 1R2T a determinate 3 x 3 system (x force, z force and
    /// the moment about y, `r_z u_x - r_x u_z`, against the weight's `-c_x m g`), whose
    /// solution by hand must be the tensions where it lies within the limits and an
    /// infeasible verdict (certified by the exact method) where it does not. Under 2T the
    /// centre of mass does not matter.
    #[test]
    fn a_planar_bar_balances_its_moment_under_1r2t_only() {
        use nalgebra::{Matrix3, Vector3};
        let cables = [(-1.0, 1.0, -0.2), (1.0, 1.0, 0.2), (1.0, -1.0, 0.2)];
        let mut a = Matrix3::zeros();
        for (j, (px, pz, ax)) in cables.iter().enumerate() {
            let (ux, uz) = (px - ax, *pz);
            let n = f64::hypot(ux, uz);
            a[(0, j)] = ux / n;
            a[(1, j)] = uz / n;
            a[(2, j)] = -ax * uz / n;
        }
        let (mut yes, mut no) = (0, 0);
        let two_t = Analysis::new(&planar("2T", 1.0, &cables, 0.0))
            .evaluator()
            .evaluate([0.0; 3]);
        for k in -6..=6 {
            let c = k as f64 * 0.05;
            let t = a
                .lu()
                .solve(&Vector3::new(0.0, 2.0 * G, -c * 2.0 * G))
                .unwrap();
            let config = planar("1R2T", 1.0, &cables, c);
            let rec = Analysis::new(&config).evaluator().evaluate([0.0; 3]);
            assert_eq!(rec.recoveries, [0; 4], "c = {c}: {}", rec.detail);
            if t.iter().all(|x| (1.0 + 1e-6..=1000.0).contains(x)) {
                yes += 1;
                assert_eq!(rec.status, PointStatus::Feasible, "c = {c}: {t}");
                for (r, e) in rec.tensions.iter().zip(t.iter()) {
                    assert!(close(*r, *e), "c = {c}: {:?} against {t}", rec.tensions);
                }
            } else if t.iter().any(|&x| x < 1.0 - 1e-6) {
                no += 1;
                assert_eq!(rec.status, PointStatus::Infeasible, "c = {c}: {t}");
            }
            let rec = Analysis::new(&planar("2T", 1.0, &cables, c))
                .evaluator()
                .evaluate([0.0; 3]);
            assert_eq!(rec.tensions, two_t.tensions, "2T ignores the moment");
        }
        assert!(yes > 0 && no > 0, "{yes} feasible, {no} infeasible offsets");
    }

    /// A point mass under four cables from (+-1, +-1, 1) as 3T: the weight shared
    /// equally, `t = m g sqrt(3) / 4`, by the exact method (the six-row problem of a
    /// point mass has zero moment rows, which it cannot certify).
    #[test]
    fn a_point_mass_as_3t_is_solved_by_the_exact_method() {
        let mut src = String::from(
            "[platform]\nmass = 2.0\ninertia = [0.01, 0.01, 0.01]\nmotion = \"3T\"\n[cable]\n\
             diameter = 0.004\ntension_min = 0.0\ntension_max = 1000.0\n[solver]\nmethod = \"nullspace\"\n",
        );
        for (i, (x, y)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .iter()
            .enumerate()
        {
            src.push_str(&format!(
                "[[cables]]\nname = \"C{i}\"\npulley = [{x:?}, {y:?}, 1.0]\nanchor = [0.0, 0.0, 0.0]\n"
            ));
        }
        let config = Config::from_str_with_sets(&src, "crane.toml", &[]).unwrap();
        let rec = Analysis::new(&config).evaluator().evaluate([0.0; 3]);
        assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
        let t = 2.0 * G * 3f64.sqrt() / 4.0;
        assert!(
            rec.tensions.iter().all(|&x| close(x, t)),
            "{:?}",
            rec.tensions
        );
        let six =
            Config::from_str_with_sets(&src.replace("motion = \"3T\"\n", ""), "crane.toml", &[])
                .unwrap();
        let rec = Analysis::new(&six).evaluator().evaluate([0.0; 3]);
        assert_eq!(rec.status, PointStatus::SolverError, "{}", rec.detail);
    }

    #[test]
    fn a_planar_pattern_needs_the_robot_in_the_x_z_plane() {
        let src =
            "[platform]\nmass = 2.0\ninertia = [0.01, 0.01, 0.01]\nmotion = \"2T\"\n[cable]\n\
                   diameter = 0.004\ntension_min = 0.0\ntension_max = 1000.0\n\
                   [[cables]]\nname = \"A\"\npulley = [1.0, 0.5, 1.0]\nanchor = [0.0, 0.0, 0.0]\n\
                   [grid]\nx = [0.0, 0.0]\ny = [-0.1, 0.1]\nz = [0.0, 0.0]\nstep = 0.1\n";
        let e = Config::from_str_with_sets(src, "p.toml", &[])
            .unwrap_err()
            .to_string();
        for needle in [
            "cables[0].pulley",
            "x-z plane",
            "y = 0.5",
            "grid.y",
            "[0.0, 0.0]",
        ] {
            assert!(e.contains(needle), "{needle} in {e}");
        }
        let bad = src.replace("\"2T\"", "\"planar\"");
        let e = Config::from_str_with_sets(&bad, "p.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("platform.motion") && e.contains("\"1R2T\""),
            "{e}"
        );
    }
}
