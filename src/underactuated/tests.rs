use super::*;
use crate::kinematics::cable_geometry;
use nalgebra::{DVector, Vector6};

/// A config from TOML text.
fn config(src: &str) -> Config {
    Config::from_str_with_sets(src, "test.toml", &[]).unwrap()
}

/// A symmetric 3-cable crane: pulleys on a circle of radius 2 m at height 5 m, 120 deg
/// apart, every cable anchored at the centre of mass.
fn crane3(com: [f64; 3]) -> String {
    let mut s = format!(
        "name = \"crane3\"\ngravity = [0.0, 0.0, -9.81]\n[platform]\nmass = 2.0\n\
         inertia = [0.01, 0.01, 0.01]\ncom = [{}, {}, {}]\n\
         [cable]\ndiameter = 0.004\ntension_min = 0.0\ntension_max = 100.0\n",
        com[0], com[1], com[2]
    );
    for k in 0..3 {
        let a = (90.0 + 120.0 * k as f64).to_radians();
        s += &format!(
            "[[cables]]\nname = \"C{}\"\npulley = [{}, {}, 5.0]\nanchor = [0.0, 0.0, 0.0]\n",
            k + 1,
            2.0 * a.cos(),
            2.0 * a.sin()
        );
    }
    s
}

/// A 4-cable suspended platform: pulleys at (+-2, +-2, 5), anchors at (+-0.2, +-0.1, 0)
/// on the platform, centre of mass at `com`. NB: not a square: with the anchors on the
/// pulleys' diagonals every cable meets the z axis, no cable has a moment about it at
/// the level pose, and the tensions there are not unique.
fn platform4(com: [f64; 3], orientation: [f64; 3]) -> String {
    let mut s = format!(
        "name = \"platform4\"\ngravity = [0.0, 0.0, -9.81]\n[platform]\nmass = 3.0\n\
         inertia = [0.02, 0.02, 0.04]\ncom = [{}, {}, {}]\norientation = [{}, {}, {}]\n\
         [cable]\ndiameter = 0.004\ntension_min = 0.0\ntension_max = 1000.0\n",
        com[0], com[1], com[2], orientation[0], orientation[1], orientation[2]
    );
    for (k, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        s += &format!(
            "[[cables]]\nname = \"C{}\"\npulley = [{}, {}, 5.0]\nanchor = [{}, {}, 0.0]\n",
            k + 1,
            2.0 * sx,
            2.0 * sy,
            0.2 * sx,
            0.1 * sy
        );
    }
    s
}

/// `|W t - w_req|` at the solved pose, from the kinematics and the wrench directly.
fn check_balance(c: &Config, e: &Equilibrium) -> f64 {
    let rotation = Rotation3::from_euler_angles(e.rpy[0], e.rpy[1], e.rpy[2]);
    let mut w = Vector6::zeros();
    for (route, &t) in c.routes.iter().zip(&e.tensions) {
        let arm = rotation * route.anchor;
        let g = cable_geometry(&route.pulley, &(Vector3::from(e.position) + arm)).unwrap();
        let m = arm.cross(&g.unit);
        w += t * Vector6::new(g.unit.x, g.unit.y, g.unit.z, m.x, m.y, m.z);
    }
    let req = required_wrench(
        &c.platform,
        &rotation,
        &c.gravity,
        &LoadCase::acceleration("static", Vector3::zeros()),
    );
    (w - req).norm()
}

/// The 3-cable point-mass crane on its axis: by symmetry every tension is
/// `m g L / (3 h)` (h the height of the pulleys above the mass); off the axis the 3 x 3
/// system, checked by its balance.
#[test]
fn three_cable_point_mass_crane_by_hand() {
    let c = config(&crane3([0.0; 3]));
    let statics = Statics::new(&c).unwrap();
    assert_eq!(statics.kind(), Kind::PointMass);
    let e = statics.solve([0.0, 0.0, 2.0]);
    assert_eq!(e.outcome, Outcome::Feasible);
    let (h, l) = (3.0, (3.0f64 * 3.0 + 2.0 * 2.0).sqrt());
    let t = 2.0 * 9.81 * l / (3.0 * h);
    for (i, ti) in e.tensions.iter().enumerate() {
        assert!((ti - t).abs() < 1e-9 * t, "t{}: {ti} vs {t}", i + 1);
        assert!((e.lengths[i] - l).abs() < 1e-12);
    }
    assert_eq!(e.stable, Some(true));
    // Off the axis, inside the triangle of the pulleys: balanced, all positive.
    let e = statics.solve([0.3, -0.2, 1.0]);
    assert_eq!(e.outcome, Outcome::Feasible);
    assert!(check_balance(&c, &e) < 1e-9);
    // Outside the triangle a cable would have to push.
    let e = statics.solve([3.0, 0.0, 1.0]);
    assert_eq!(e.outcome, Outcome::TensionMin);
    assert!(e.tensions.iter().any(|&t| t < 0.0));
    assert!(check_balance(&c, &e) < 1e-9);
    // Heavier than the cables can hold: tension_max.
    let heavy =
        Config::from_str_with_sets(&crane3([0.0; 3]), "t", &["platform.mass=40".into()]).unwrap();
    let e = Statics::new(&heavy).unwrap().solve([0.0, 0.0, 2.0]);
    assert_eq!(e.outcome, Outcome::TensionMax);
}

/// The symmetric 4-cable platform with its centre of mass below the anchors, at the
/// centre: it hangs level, with equal tensions `m g L / (4 h)`, and is stable.
#[test]
fn symmetric_four_cable_platform_hangs_level() {
    let c = config(&platform4([0.0, 0.0, -0.1], [0.0; 3]));
    let statics = Statics::new(&c).unwrap();
    assert_eq!(statics.kind(), Kind::RigidBody { free: 2 });
    // Started tilted: it must come back to level.
    let tilted = config(&platform4([0.0, 0.0, -0.1], [0.2, -0.15, 0.0]));
    for c in [&c, &tilted] {
        let e = Statics::new(c).unwrap().solve([0.0, 0.0, 2.0]);
        assert_eq!(e.outcome, Outcome::Feasible, "{e:?}");
        assert!(
            e.rpy[0].abs() < 1e-9 && e.rpy[1].abs() < 1e-9,
            "{:?}",
            e.rpy
        );
        let (h, d) = (3.0, (1.8f64 * 1.8 + 1.9 * 1.9).sqrt());
        let l = (h * h + d * d).sqrt();
        let t = 3.0 * 9.81 * l / (4.0 * h);
        for ti in &e.tensions {
            assert!((ti - t).abs() < 1e-8 * t, "{ti} vs {t}");
        }
        assert_eq!(e.stable, Some(true));
        assert!(e.stiffness_min.unwrap() > 0.0);
        assert!(check_balance(c, &e) < 1e-9);
    }
}

/// Solves the pose `(x, y, z, yaw)` at which the cable lengths are `lengths` with roll
/// and pitch given (Newton with a difference Jacobian): the motion with rigid cables.
fn pose_at_lengths(c: &Config, lengths: &[f64], guess: [f64; 4], rp: [f64; 2]) -> [f64; 4] {
    let f = |q: &[f64; 4]| -> DVector<f64> {
        let r = Rotation3::from_euler_angles(rp[0], rp[1], q[3]);
        DVector::from_iterator(
            4,
            c.routes.iter().zip(lengths).map(|(route, l)| {
                let a = Vector3::new(q[0], q[1], q[2]) + r * route.anchor;
                cable_geometry(&route.pulley, &a).unwrap().length - l
            }),
        )
    };
    let mut q = guess;
    for _ in 0..50 {
        let r = f(&q);
        if r.norm() < 1e-13 {
            break;
        }
        let mut j = DMatrix::zeros(4, 4);
        for k in 0..4 {
            let (mut p, mut m) = (q, q);
            p[k] += 1e-7;
            m[k] -= 1e-7;
            j.set_column(k, &((f(&p) - f(&m)) / 2e-7));
        }
        let step = j.lu().solve(&(-r)).unwrap();
        for k in 0..4 {
            q[k] += step[k];
        }
    }
    assert!(f(&q).norm() < 1e-10, "no pose at these lengths");
    q
}

/// The potential energy `-m g . (G + R c)` at roll and pitch `rp` with the cable
/// lengths held (rigid cables).
fn potential(c: &Config, lengths: &[f64], guess: [f64; 4], rp: [f64; 2]) -> f64 {
    let q = pose_at_lengths(c, lengths, guess, rp);
    let r = Rotation3::from_euler_angles(rp[0], rp[1], q[3]);
    let com = Vector3::new(q[0], q[1], q[2]) + r * c.platform.com;
    -c.platform.mass * c.gravity.dot(&com)
}

/// A second method: with the cable lengths of the solved equilibrium held, the
/// potential energy over roll and pitch is smallest at the solved angles (a pattern
/// search), and rises in every direction around them. Centre of mass offset sideways,
/// position off the centre: the platform hangs visibly tilted.
#[test]
fn equilibrium_minimises_the_potential_at_fixed_lengths() {
    let scampi = std::fs::read_to_string("configs/scampi.toml").unwrap();
    for (src, position) in [
        (
            platform4([0.04, -0.03, -0.15], [0.0, 0.0, 0.1]),
            [0.0, 0.0, 2.0],
        ),
        (
            platform4([0.0, 0.0, -0.1], [0.0, 0.0, 0.1]),
            [0.9, -0.6, 2.5],
        ),
        (
            platform4([-0.05, 0.1, -0.05], [0.0, 0.0, 0.1]),
            [-0.7, 0.4, 3.5],
        ),
        // SCAMPI at a corner of its grid, tilted by about 25 degrees.
        (scampi.clone(), [-0.5, -4.5, 2.0]),
        (scampi, [1.0, 0.5, 5.5]),
    ] {
        let c = config(&src);
        let e = Statics::new(&c).unwrap().solve(position);
        assert_eq!(e.outcome, Outcome::Feasible, "{e:?}");
        assert!(check_balance(&c, &e) < 1e-8);
        let tilt = e.rpy[0].abs().max(e.rpy[1].abs());
        assert!(tilt > 0.02, "the case should tilt: {:?}", e.rpy);
        let guess = [position[0], position[1], position[2], e.rpy[2]];
        let v = |rp: [f64; 2]| potential(&c, &e.lengths, guess, rp);
        // Pattern search from level.
        let (mut p, mut step) = ([0.0, 0.0], 0.1);
        let mut best = v(p);
        while step > 1e-6 {
            let mut moved = false;
            for d in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]] {
                let q = [p[0] + step * d[0], p[1] + step * d[1]];
                let vq = v(q);
                if vq < best {
                    (p, best, moved) = (q, vq, true);
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        // NB: the potential is flat to second order at its minimum: 1e-5 rad in angle
        // is 1e-10 relative in energy.
        assert!(
            (p[0] - e.rpy[0]).abs() < 2e-4 && (p[1] - e.rpy[1]).abs() < 2e-4,
            "minimum at {p:?}, equilibrium at {:?}",
            e.rpy
        );
        let v0 = v([e.rpy[0], e.rpy[1]]);
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let d = [1e-3 * a.cos(), 1e-3 * a.sin()];
            assert!(v([e.rpy[0] + d[0], e.rpy[1] + d[1]]) > v0);
        }
    }
}

/// The stiffness of cables and weight at constant tension is `-d(W t - w_req)/d(pose)`
/// (the platform's net wrench), by central differences, with the rotation applied on
/// the left as in `crate::cable::stiffness`; with a pulley radius too.
#[test]
fn total_stiffness_is_minus_the_derivative_of_the_net_wrench() {
    for radius in [0.0, 0.05] {
        let src = platform4([0.03, -0.02, -0.12], [0.1, -0.05, 0.2])
            + &format!("[pulley]\nradius = {radius}\naxis = [0.0, 0.0, 1.0]\n");
        let c = config(&src);
        let t = [11.0, 7.0, 9.0, 13.0];
        let position = Vector3::new(0.3, -0.4, 2.2);
        let net = |g: &Vector3<f64>, r: &Rotation3<f64>| -> Vector6<f64> {
            let mut w = Vector6::zeros();
            for (route, ti) in c.routes.iter().zip(t) {
                let arm = r * route.anchor;
                let geo = cable_geometry(&route.pulley, &(g + arm)).unwrap();
                let m = arm.cross(&geo.unit);
                w += ti * Vector6::new(geo.unit.x, geo.unit.y, geo.unit.z, m.x, m.y, m.z);
            }
            let req = required_wrench(
                &c.platform,
                r,
                &c.gravity,
                &LoadCase::acceleration("s", Vector3::zeros()),
            );
            w - req
        };
        let r0 = c.orientation;
        let geometry: Vec<_> = c
            .routes
            .iter()
            .map(|route| cable_geometry(&route.pulley, &(position + r0 * route.anchor)).unwrap())
            .collect();
        let (k, _) = total_stiffness(&c, &position, &r0, &geometry, &t).unwrap();
        let h = 1e-6;
        for j in 0..6 {
            let mut d = Vector6::zeros();
            d[j] = h;
            let shift = |s: f64| {
                let dx = Vector3::new(d[0], d[1], d[2]) * s;
                let dr = Rotation3::new(Vector3::new(d[3], d[4], d[5]) * s);
                net(&(position + dx), &(dr * r0))
            };
            let fd = -(shift(1.0) - shift(-1.0)) / (2.0 * h);
            for i in 0..6 {
                assert!(
                    (fd[i] - k[(i, j)]).abs() < 1e-5 * k.abs().max().max(1.0),
                    "radius {radius}, K[{i}][{j}] = {} vs {}",
                    k[(i, j)],
                    fd[i]
                );
            }
        }
    }
}

/// Stability agrees with the potential energy's curvature at fixed lengths: a
/// centre of mass below the anchors is stable (energy rises), one high above them is
/// not (energy falls in some direction), at the level equilibrium of the symmetric
/// platform (level by symmetry whatever the height of the centre of mass).
#[test]
fn stability_agrees_with_the_energy() {
    for (height, stable) in [(-0.1, true), (1.5, false)] {
        let c = config(&platform4([0.0, 0.0, height], [0.0; 3]));
        let statics = Statics::new(&c).unwrap();
        let g = Vector3::new(0.0, 0.0, 2.0);
        let (w, req, geometry) = statics.system(&g, &Rotation3::identity()).unwrap();
        let t = least_squares(&w, &req);
        assert!((&w * &t - &req).norm() < 1e-10, "level is an equilibrium");
        let (s, smallest) = statics.stability(&[0.0; 3], &g, &[0.0, 0.0], &t).unwrap();
        assert_eq!(s, stable, "com height {height}: smallest {smallest:?}");
        let lengths: Vec<f64> = geometry.iter().map(|x| x.length).collect();
        let v = |rp: [f64; 2]| potential(&c, &lengths, [0.0, 0.0, 2.0, 0.0], rp);
        let v0 = v([0.0, 0.0]);
        let falls = (0..8).any(|k| {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            v([1e-3 * a.cos(), 1e-3 * a.sin()]) < v0
        });
        assert_eq!(!falls, stable, "com height {height}");
    }
}

/// Which configs are under-actuated, and which keep the wrench-feasible analysis.
#[test]
fn kinds_of_configs() {
    let scampi = Config::load("configs/scampi.toml".as_ref(), &[]).unwrap();
    assert_eq!(Kind::of(&scampi), Some(Kind::RigidBody { free: 2 }));
    let crane4 = Config::load("tests/fixtures/crane-point-mass.toml".as_ref(), &[]).unwrap();
    assert_eq!(Kind::of(&crane4), None, "a redundant point mass");
    let as_3t = Config::load(
        "configs/scampi.toml".as_ref(),
        &["platform.motion=\"3T\"".into()],
    )
    .unwrap();
    assert_eq!(Kind::of(&as_3t), None, "4 cables for 3 rows");
    let paper = Config::load("configs/paper.toml".as_ref(), &[]).unwrap();
    assert_eq!(Kind::of(&paper), None);
    let c3 = config(&crane3([0.0; 3]));
    assert_eq!(Kind::of(&c3), Some(Kind::PointMass));
    // The same crane with its centre of mass below the common anchor: a pendulum, a
    // rigid body of 3 cables with every angle free.
    let c3r = config(&crane3([0.0, 0.0, -0.2]));
    assert_eq!(Kind::of(&c3r), Some(Kind::RigidBody { free: 3 }));
}

/// The 3-cable pendulum (cables to one point, centre of mass 0.2 m below it): it hangs
/// with the centre of mass straight below the common anchor, with the point mass's
/// tensions; turning about the plumb line through the anchor costs nothing, so the
/// reduced stiffness has a zero eigenvalue (neutral, not stable).
#[test]
fn three_cable_pendulum_hangs_plumb() {
    let point = config(&crane3([0.0; 3]));
    let pendulum = config(&crane3([0.0, 0.0, -0.2]));
    let position = [0.4, 0.3, 1.5];
    let a = Statics::new(&point).unwrap().solve(position);
    let b = Statics::new(&pendulum).unwrap().solve(position);
    assert!(
        matches!(b.outcome, Outcome::Feasible | Outcome::Unstable),
        "{b:?}"
    );
    let r = Rotation3::from_euler_angles(b.rpy[0], b.rpy[1], b.rpy[2]);
    let c_w = r * pendulum.platform.com;
    assert!(
        c_w.x.abs() < 1e-9 && c_w.y.abs() < 1e-9 && c_w.z < 0.0,
        "{c_w:?}"
    );
    for (ta, tb) in a.tensions.iter().zip(&b.tensions) {
        assert!((ta - tb).abs() < 1e-8 * ta.abs(), "{ta} vs {tb}");
    }
    assert!(check_balance(&pendulum, &b) < 1e-9);
    assert!(b.stiffness_min.unwrap().abs() < 1e-6, "{b:?}");
}

/// One CSV row per equilibrium, as many fields as the header, no NaN, and a map that
/// the voxel-map reader accepts.
#[test]
fn rows_match_the_header_and_read_back() {
    let c = config(&crane3([0.0; 3]));
    let statics = Statics::new(&c).unwrap();
    // At the pulleys' height no vertical force; at a pulley no cable direction.
    let points = [
        [0.0, 0.0, 2.0],
        [3.0, 0.0, 1.0],
        [0.0, 0.0, 5.0],
        [0.0, 2.0, 5.0],
    ];
    let eqs = solve_all(&statics, &points);
    assert_eq!(eqs[2].outcome, Outcome::NoEquilibrium);
    assert_eq!(eqs[3].outcome, Outcome::InvalidPose);
    let mut text = header(3);
    let fields = text.trim_end().split(',').count();
    for e in &eqs {
        let mut row = String::new();
        format_row(&mut row, e);
        assert!(
            row.trim_end()
                .split(',')
                .all(|f| f.parse::<f64>().map_or(true, f64::is_finite)),
            "{row}"
        );
        let n = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(row.as_bytes())
            .records()
            .next()
            .unwrap()
            .unwrap()
            .len();
        assert_eq!(n, fields, "{row}");
        text += &row;
    }
    let map = crate::voxel_map::VoxelMap::read("map.csv", text.as_bytes());
    assert!(map.is_ok(), "{:?}", map.err());
}

/// Where the measured SCAMPI data set lies, relative to the repository root.
const SCAMPI_DIR: &str = "../shared/data/measured/scampi";

/// The error statistics of the equilibrium orientation at the measured SCAMPI poses:
/// each sample's measured position and yaw are commanded, roll and pitch solved and
/// compared with the measured ones (tilt error: the angle between the measured and
/// the solved platform z axes). Skips, saying so, where the data set is absent.
#[test]
fn scampi_equilibrium_matches_the_measured_tilt() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join(SCAMPI_DIR).join("scampi_real_1000.csv");
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!(
            "skipped: {SCAMPI_DIR} is absent, so the measured SCAMPI poses cannot be compared here"
        );
        return;
    };
    let c = Config::load(&root.join("configs/scampi.toml"), &[]).unwrap();
    let statics = Statics::new(&c).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let head = reader.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let [x, y, z, qw, qx, qy, qz] = ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"].map(col);
    let (mut tilt, mut roll, mut pitch, mut measured_tilt) = (vec![], vec![], vec![], vec![]);
    for rec in reader.records() {
        let rec = rec.unwrap();
        let v = |i: usize| rec[i].parse::<f64>().unwrap();
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            v(qw),
            v(qx),
            v(qy),
            v(qz),
        ));
        let (r, p, yaw) = q.euler_angles();
        let e = statics.solve_from([v(x), v(y), v(z)], &[0.0, 0.0, yaw]);
        assert_eq!(e.outcome, Outcome::Feasible, "{e:?}");
        assert!(check_balance(&c, &e) < 1e-8 * 43.164);
        let solved = Rotation3::from_euler_angles(e.rpy[0], e.rpy[1], e.rpy[2]);
        let z_axis = |rot: &Rotation3<f64>| rot * Vector3::z();
        let measured = q.to_rotation_matrix();
        tilt.push(z_axis(&solved).angle(&z_axis(&measured)).to_degrees());
        roll.push((e.rpy[0] - r).abs().to_degrees());
        pitch.push((e.rpy[1] - p).abs().to_degrees());
        measured_tilt.push(z_axis(&measured).angle(&Vector3::z()).to_degrees());
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        (at(0.5), at(0.95), v[v.len() - 1])
    };
    let (t50, t95, tmax) = stats(&mut tilt);
    let (r50, r95, _) = stats(&mut roll);
    let (p50, p95, _) = stats(&mut pitch);
    let (m50, m95, _) = stats(&mut measured_tilt);
    eprintln!(
        "SCAMPI, {} samples: tilt error median {t50:.2} deg, 95th percentile {t95:.2}, max {tmax:.2}; \
         roll {r50:.2} / {r95:.2}; pitch {p50:.2} / {p95:.2}; measured tilt itself {m50:.2} / {m95:.2}",
        tilt.len()
    );
    // The model explains the tilt: its error is well below the tilt itself.
    assert!(
        t50 < 0.5 * m50,
        "median tilt error {t50} vs measured tilt {m50}"
    );
}

/// With an elastic cable the commanding lengths are the unstretched ones of the
/// tension law (`l = L / (1 + t / (E A))` for the linear law); the equilibrium pose and
/// tensions are those of the rigid cable.
#[test]
fn elastic_cables_are_commanded_by_their_unstretched_lengths() {
    let rigid = config(&platform4([0.02, 0.0, -0.1], [0.0; 3]));
    let src = platform4([0.02, 0.0, -0.1], [0.0; 3]).replace(
        "tension_min = 0.0",
        "tension_min = 0.0\nmodel = \"linear\"\nmodulus = 1e9",
    );
    let elastic = config(&src);
    let position = [0.3, 0.2, 2.5];
    let a = Statics::new(&rigid).unwrap().solve(position);
    let b = Statics::new(&elastic).unwrap().solve(position);
    assert_eq!(a.outcome, Outcome::Feasible);
    assert_eq!(a.rpy, b.rpy);
    let ea = 1e9 * std::f64::consts::PI * 0.004f64.powi(2) / 4.0;
    for i in 0..4 {
        let l = a.lengths[i] / (1.0 + a.tensions[i] / ea);
        assert!((b.lengths[i] - l).abs() < 1e-12, "{} vs {l}", b.lengths[i]);
        assert!(b.lengths[i] < a.lengths[i]);
    }
}

/// Five cables on a rigid body: the pitch and yaw are commanded, the roll settles;
/// the weight is balanced there and the commanded angles are held.
#[test]
fn five_cables_leave_the_roll_free() {
    let src = platform4([0.01, 0.02, -0.1], [0.0, 0.05, 0.1])
        + "[[cables]]\nname = \"C5\"\npulley = [0.0, 2.5, 5.0]\nanchor = [0.0, 0.1, 0.0]\n";
    let c = config(&src);
    let statics = Statics::new(&c).unwrap();
    assert_eq!(statics.kind(), Kind::RigidBody { free: 1 });
    let e = statics.solve([0.2, 0.1, 2.5]);
    assert!(e.outcome != Outcome::NoEquilibrium, "{e:?}");
    assert_eq!(e.tensions.len(), 5);
    assert_eq!((e.rpy[1], e.rpy[2]), (0.05, 0.1));
    assert!(check_balance(&c, &e) < 1e-9);
}
