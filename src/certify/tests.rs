use super::*;
use crate::kinematics::{structure_matrix_only, Pose};
use crate::margin::MarginEvaluator;
use crate::random::SplitMix64;
use crate::workspace::{Analysis, PointStatus};
use nalgebra::DMatrix;
use nalgebra::Vector3;

fn load(path: &str, sets: &[&str]) -> Config {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Config::load(path.as_ref(), &sets).unwrap()
}

/// A random 8-cable robot in the crossed arrangement of the paper's (upper pulleys
/// to lower anchors and the reverse) on a 2 m frame, every coordinate jittered; with
/// `radius > 0` every pulley has that radius and a swivel axis tilted up to ~30
/// degrees from +z.
fn random_robot(seed: u64, radius: f64) -> Config {
    let mut rng = SplitMix64::new(seed);
    let mut j = |s: f64| s * (2.0 * rng.uniform() - 1.0);
    let mut cables = String::new();
    let corners = [(-1.0, 1.0), (1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    for (k, &(sx, sy)) in corners.iter().chain(corners.iter()).enumerate() {
        let upper = k < 4;
        let pz = if upper { 2.0 } else { 0.0 };
        let az = if upper { -0.1 } else { 0.1 };
        let axis = if radius > 0.0 {
            format!("\nradius = {radius}\naxis = [{}, {}, 1.0]", j(0.5), j(0.5))
        } else {
            String::new()
        };
        cables.push_str(&format!(
            "[[cables]]\nname = \"C{}\"\npulley = [{}, {}, {}]\nanchor = [{}, {}, {}]{axis}\n",
            k + 1,
            sx * (1.0 + j(0.1)),
            sy * (1.0 + j(0.1)),
            pz + j(0.1),
            sx * (0.1 + j(0.02)),
            sy * (0.1 + j(0.02)),
            az + j(0.02),
        ));
    }
    let src = format!(
        "name = \"random\"\n[platform]\nmass = 2.0\ninertia = [0.01, 0.01, 0.01]\n\
         [cable]\ndiameter = 0.004\ntension_min = 5.0\ntension_max = 300.0\nmodel = \"rigid\"\n\
         {cables}\
         [[load_cases]]\nname = \"static\"\nacceleration = [0.0, 0.0, 0.0]\n\
         [[load_cases]]\nname = \"xy3\"\nacceleration = [3.0, -2.0, 0.0]\n\
         [grid]\nx = [-0.7, 0.7]\ny = [-0.7, 0.7]\nz = [0.3, 1.7]\nstep = 0.1\n"
    );
    // NB: a TOML table after [[cables]] entries would belong to the last one; every
    // key above is either before them or a table of its own.
    Config::from_str_with_sets(&src, "random.toml", &[]).unwrap()
}

fn extent(config: &Config) -> Region {
    run::extent(config.grid.as_ref().unwrap())
}

fn point_in(rng: &mut SplitMix64, r: &Region) -> [f64; 3] {
    [0, 1, 2].map(|a| {
        let t = rng.uniform();
        (r.lo[a] + t * (r.hi[a] - r.lo[a])).clamp(r.lo[a], r.hi[a])
    })
}

/// Every structure matrix at a point of a box lies in the box's interval columns.
#[test]
fn enclosure_holds_every_point_of_the_box() {
    let robots = [
        load("configs/paper.toml", &[]),
        random_robot(3, 0.0),
        random_robot(4, 0.05),
    ];
    let mut rng = SplitMix64::new(1);
    for config in &robots {
        let root = extent(config);
        let mut w = DMatrix::zeros(6, config.cable_count());
        let mut enclosed = 0;
        for b in 0..300 {
            let size = [1e-3, 1e-2, 1e-1][b % 3];
            let c = point_in(&mut rng, &root);
            let region = Region {
                lo: c.map(|v| v - size * rng.uniform()),
                hi: c.map(|v| v + size * rng.uniform()),
            };
            let Some(cols) = enclose_columns(config, &region) else {
                continue;
            };
            enclosed += 1;
            for _ in 0..20 {
                let p = point_in(&mut rng, &region);
                let pose = Pose {
                    position: p.into(),
                    rotation: config.orientation,
                };
                structure_matrix_only(&config.routes, &pose, &mut w).unwrap();
                for (i, col) in cols.iter().enumerate() {
                    for a in 0..6 {
                        assert!(
                            col[a].contains(w[(a, i)]),
                            "{:?}: cable {i} row {a}: {} not in {:?}",
                            config.name,
                            w[(a, i)],
                            col[a]
                        );
                    }
                }
            }
        }
        assert!(enclosed > 250, "{enclosed} boxes enclosed");
    }
}

/// The gradients hold the mean-value theorem over a box: the structure matrix at any
/// point `x` lies in its value at the centre plus the gradient enclosure times
/// `x - x0`, on robots with and without pulley radii; and their widths shrink with
/// the box (a gradient enclosure that did not would make the centred form useless).
#[test]
fn gradients_enclose_the_change_over_the_box() {
    let robots = [
        load("configs/paper.toml", &[]),
        random_robot(3, 0.0),
        random_robot(4, 0.05),
    ];
    let mut rng = SplitMix64::new(4);
    for config in &robots {
        let certifier = Certifier::new(config).unwrap();
        let root = extent(config);
        let mut w = DMatrix::zeros(6, config.cable_count());
        let (mut centre, mut grads) = (Vec::new(), Vec::new());
        let mut checked = 0;
        for b in 0..300 {
            let size = [1e-3, 1e-2, 1e-1][b % 3];
            let c = point_in(&mut rng, &root);
            let region = Region {
                lo: c.map(|v| v - size * rng.uniform()),
                hi: c.map(|v| v + size * rng.uniform()),
            };
            let x0 = region.centre();
            if certifier.enclose_gradients(&region, &mut grads).is_none()
                || certifier
                    .enclose(&Region { lo: x0, hi: x0 }, &mut centre)
                    .is_none()
            {
                continue;
            }
            checked += 1;
            for _ in 0..20 {
                let p = point_in(&mut rng, &region);
                let pose = Pose {
                    position: p.into(),
                    rotation: config.orientation,
                };
                structure_matrix_only(&config.routes, &pose, &mut w).unwrap();
                for i in 0..config.cable_count() {
                    for r in 0..6 {
                        let mut e = centre[i][r];
                        for a in 0..3 {
                            e = e + grads[i][r][a] * (Interval::point(p[a]) - x0[a]);
                        }
                        assert!(
                            e.contains(w[(r, i)]),
                            "{:?}: cable {i} row {r}: {} not in {e:?}",
                            config.name,
                            w[(r, i)]
                        );
                    }
                }
            }
        }
        assert!(checked > 250, "{checked}");
    }
    // NB: the widths of the gradients over nested boxes shrink towards the point's.
    let config = load("configs/paper.toml", &[]);
    let certifier = Certifier::new(&config).unwrap();
    let mut grads = Vec::new();
    let widths: Vec<f64> = [1e-1, 1e-2, 1e-3]
        .iter()
        .map(|h| {
            let c = [0.1, -0.05, 0.4];
            let region = Region {
                lo: c.map(|v| v - h),
                hi: c.map(|v| v + h),
            };
            certifier.enclose_gradients(&region, &mut grads).unwrap();
            grads
                .iter()
                .flatten()
                .flatten()
                .map(|g| g.width())
                .fold(0.0, f64::max)
        })
        .collect();
    assert!(
        widths[1] < 0.2 * widths[0] && widths[2] < 0.2 * widths[1],
        "{widths:?}"
    );
}

/// The enclosure is tight to first order: over a 1 mm box its width is a small
/// multiple of the variation of the column over the box.
#[test]
fn enclosure_is_narrow_on_small_boxes() {
    let config = load("configs/paper.toml", &[]);
    let c = [0.1, -0.05, 0.4];
    let region = Region {
        lo: c.map(|v| v - 5e-4),
        hi: c.map(|v| v + 5e-4),
    };
    let cols = enclose_columns(&config, &region).unwrap();
    for col in &cols {
        for v in col {
            // NB: |du/dx| <= 1/L_c ~ 2 /m for these cables: 1 mm moves u by ~ 2e-3.
            assert!(v.width() < 2e-2, "{v:?}");
        }
    }
}

/// At a single position the facets' signed distances are the capacity margin: the
/// smallest over the sets of five cables, both signs and the load cases of the
/// normalised distance equals [`crate::margin`]'s hyperplane margin with a moment
/// scale of 1 m (an independent algorithm: a tree of orthogonal complements, not wedge
/// products), up to rounding.
#[test]
fn facet_distances_at_a_point_are_the_capacity_margin() {
    let robots = [
        load("configs/paper.toml", &[]),
        load("configs/cogiro.toml", &[]),
        random_robot(8, 0.03),
    ];
    let mut rng = SplitMix64::new(2);
    for config in &robots {
        let certifier = Certifier::new(config).unwrap();
        let analysis = Analysis::new(config);
        let root = extent(config);
        let mut w = DMatrix::zeros(6, config.cable_count());
        let mut margin = MarginEvaluator::default();
        let mut compared = 0;
        for _ in 0..40 {
            let p = point_in(&mut rng, &root);
            let pose = Pose {
                position: p.into(),
                rotation: config.orientation,
            };
            if structure_matrix_only(&config.routes, &pose, &mut w).is_err() {
                continue;
            }
            let Ok(m) = margin.margin(&w, &config.limits, 1.0, &analysis.wrenches) else {
                continue;
            };
            let mut cols = Vec::new();
            certifier
                .enclose(&Region { lo: p, hi: p }, &mut cols)
                .unwrap();
            let Some(lb) = certifier.margin_lower_bound(&cols) else {
                continue;
            };
            let scale = 0.5 * (config.limits.max - config.limits.min) * config.cable_count() as f64;
            assert!(
                lb <= m.value + 1e-9 * scale && m.value - lb < 1e-7 * scale,
                "{:?} at {p:?}: facets {lb}, margin {}",
                config.name,
                m.value
            );
            compared += 1;
        }
        assert!(compared >= 30, "{compared}");
    }
}

/// The paper's robot in the tightness setting: the 0.6 m cube of
/// configs/paper-box.toml, `tension_max = 1000` and one load case of 100 m/s^2 along x.
fn paper_ax100() -> Config {
    let mut paper = load("configs/paper-box.toml", &["cable.tension_max=1000"]);
    paper.load_cases = vec![crate::config::acceleration_case(Vector3::new(
        100.0, 0.0, 0.0,
    ))];
    paper
}

/// Draws `count` random points inside the leaves of `verdict` (leaves drawn
/// uniformly, so the small boundary boxes count as much as the large ones) and asserts
/// the point analysis agrees: feasible in `in` boxes, infeasible in `out` boxes.
/// Returns how many points were drawn (0 when there is no such leaf).
fn check_points(
    config: &Config,
    leaves: &[Leaf],
    want_in: bool,
    count: usize,
    rng: &mut SplitMix64,
) -> usize {
    let chosen: Vec<&Leaf> = leaves
        .iter()
        .filter(|l| match l.verdict {
            Verdict::In => want_in,
            Verdict::Out(_) => !want_in,
            Verdict::Undecided => false,
        })
        .collect();
    if chosen.is_empty() {
        return 0;
    }
    let analysis = Analysis::new(config).with_verdict_only(true);
    let mut ev = analysis.evaluator();
    for k in 0..count {
        let leaf = chosen[(rng.next_u64() % chosen.len() as u64) as usize];
        // NB: every 8th point a corner of the box, where an enclosure is most likely to
        // be too narrow.
        let p = if k % 8 == 0 {
            let bits = rng.next_u64();
            [0, 1, 2].map(|a| {
                if bits >> a & 1 == 1 {
                    leaf.region.hi[a]
                } else {
                    leaf.region.lo[a]
                }
            })
        } else {
            point_in(rng, &leaf.region)
        };
        let rec = ev.evaluate(p);
        let want = if want_in {
            PointStatus::Feasible
        } else {
            PointStatus::Infeasible
        };
        assert_eq!(
            rec.status,
            want,
            "{:?}: {p:?} in a box {:?} labelled {}: {}",
            config.name,
            leaf.region,
            leaf.verdict.name(),
            rec.detail
        );
    }
    count
}

/// Soundness: 10,000 random positions inside `in` boxes are all feasible, and 10,000
/// inside `out` boxes all infeasible, by the point analysis, on five robots: the
/// paper's (pulley radius 0.03 m), CoGiRo, IPAnema 1, a random 8-cable robot and a
/// random one with pulley radii and tilted swivel axes.
#[test]
fn in_boxes_are_feasible_and_out_boxes_infeasible_at_random_points() {
    // NB: depths for leaves of about 1 to 2 cm; the random robots' extent is 1.4 m.
    let robots = [
        (paper_ax100(), 15),
        (load("configs/cogiro.toml", &[]), 15),
        (load("configs/ipanema1.toml", &[]), 15),
        (random_robot(26, 0.0), 15),
        (random_robot(22, 0.04), 18),
    ];
    let mut rng = SplitMix64::new(5);
    for (config, depth) in robots {
        let certifier = Certifier::new(&config).unwrap();
        let root = extent(&config);
        let leaves = certify(&certifier, root, depth, &|_, _| {}).unwrap();
        let v = Volumes::of(&leaves, &root);
        eprintln!("{:?}: {v:?}", config.name);
        assert!(v.inner > 0.0, "{:?}: {v:?}", config.name);
        assert_eq!(
            check_points(&config, &leaves, true, 10_000, &mut rng),
            10_000
        );
        // NB: a robot feasible over its whole extent has no `out` box to check.
        if v.out > 0.0 {
            assert_eq!(
                check_points(&config, &leaves, false, 10_000, &mut rng),
                10_000
            );
        }
    }
}

/// A robot with an infeasible slab 10 mm thick (and about 1 mm more on each side)
/// between the grid planes z = 0.95 and z = 1.0 m, by construction: every cable's
/// moment about x vanishes except those of F1 and F2 (anchored at y = -0.1 and +0.1 m),
/// whose pulleys are at z = 0.98 and 0.99 m. Between those heights F1 pulls down and
/// F2 up, so their moments about x have the same sign and nothing balances them: no
/// tensions exist there at all. Below and above, the two balance each other.
fn slab_robot() -> Config {
    let cable = |name: &str, pulley: [f64; 3], anchor: [f64; 3]| {
        format!(
            "[[cables]]\nname = \"{name}\"\npulley = [{}, {}, {}]\nanchor = [{}, {}, {}]\n",
            pulley[0], pulley[1], pulley[2], anchor[0], anchor[1], anchor[2]
        )
    };
    let mut cables = String::new();
    // Forces: four cables at the centre, one up and three down.
    cables += &cable("G1", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]);
    for (k, angle) in [90.0f64, 210.0, 330.0].iter().enumerate() {
        let (s, c) = angle.to_radians().sin_cos();
        cables += &cable(&format!("G{}", k + 2), [2.0 * c, 2.0 * s, -1.0], [0.0; 3]);
    }
    // Moments about y and z: anchors on the x axis, whose moments about x vanish.
    cables += &cable("A1", [0.2, 0.0, 3.0], [0.2, 0.0, 0.0]);
    cables += &cable("A2", [-0.2, 0.0, 3.0], [-0.2, 0.0, 0.0]);
    cables += &cable("A3", [0.2, 2.0, 0.5], [0.2, 0.0, 0.0]);
    cables += &cable("A4", [-0.2, 2.0, 0.5], [-0.2, 0.0, 0.0]);
    // Moments about x.
    cables += &cable("F1", [0.0, -1.5, 0.98], [0.0, -0.1, 0.0]);
    cables += &cable("F2", [0.0, 1.5, 0.99], [0.0, 0.1, 0.0]);
    let src = format!(
        "name = \"slab\"\n[platform]\nmass = 1.0\ninertia = [0.01, 0.01, 0.01]\n\
         [cable]\ndiameter = 0.004\ntension_min = 1.0\ntension_max = 1000.0\nmodel = \"rigid\"\n\
         {cables}\
         [grid]\nx = [-0.2, 0.2]\ny = [-0.2, 0.2]\nz = [0.5, 1.5]\nstep = 0.05\n"
    );
    Config::from_str_with_sets(&src, "slab.toml", &[]).unwrap()
}

/// The slab is invisible to the grid (every grid point is feasible), and no box that
/// meets it is `in`; the certification finds it `out` inside and `undecided` at its
/// faces, or `undecided` all through at a coarse depth.
#[test]
fn a_thin_infeasible_slab_between_grid_planes_is_never_in() {
    let config = slab_robot();
    let analysis = Analysis::new(&config).with_verdict_only(true);
    let mut ev = analysis.evaluator();
    let grid = config.grid.as_ref().unwrap();
    for i in 0..grid.len() {
        let rec = ev.evaluate(grid.point(i));
        assert_eq!(
            rec.status,
            PointStatus::Feasible,
            "{:?}: {}",
            grid.point(i),
            rec.detail
        );
    }
    // NB: the point analysis sees the slab where the construction puts it.
    for z in [0.981, 0.985, 0.989] {
        assert_eq!(
            ev.evaluate([0.05, -0.03, z]).status,
            PointStatus::Infeasible
        );
    }
    let certifier = Certifier::new(&config).unwrap();
    let root = extent(&config);
    let leaves = certify(&certifier, root, 15, &|_, _| {}).unwrap();
    let mut out_in_slab = 0.0;
    for l in &leaves {
        let r = &l.region;
        let meets = r.lo[2] < 0.99 && r.hi[2] > 0.98;
        assert!(
            !(meets && l.verdict == Verdict::In),
            "an `in` box meets the slab: {r:?}"
        );
        if meets && matches!(l.verdict, Verdict::Out(_)) {
            out_in_slab += (r.hi[0] - r.lo[0]) * (r.hi[1] - r.lo[1]) * (r.hi[2] - r.lo[2]);
        }
    }
    let v = Volumes::of(&leaves, &root);
    eprintln!("slab: {v:?}, out in the slab {out_in_slab}");
    assert!(v.inner > 0.5 * v.total, "{v:?}");
    let mut rng = SplitMix64::new(9);
    assert_eq!(check_points(&config, &leaves, true, 5_000, &mut rng), 5_000);
    if v.out > 0.0 {
        assert_eq!(
            check_points(&config, &leaves, false, 5_000, &mut rng),
            5_000
        );
    }
}

/// Bisection halves the largest side, and the leaves tile the root: their volumes add
/// up to it and they come depth first.
#[test]
fn leaves_tile_the_extent() {
    let config = paper_ax100();
    let certifier = Certifier::new(&config).unwrap();
    let root = extent(&config);
    let leaves = certify(&certifier, root, 9, &|_, _| {}).unwrap();
    let v = Volumes::of(&leaves, &root);
    let whole = (0..3).map(|a| root.hi[a] - root.lo[a]).product::<f64>();
    assert!((v.total - whole).abs() < 1e-12 * whole, "{v:?}");
    assert!((v.inner + v.out + v.undecided - v.total).abs() < 1e-12 * whole);
    assert!(leaves.iter().all(|l| l.depth <= 9));
    let r = Region {
        lo: [0.0, 0.0, 0.0],
        hi: [1.0, 3.0, 2.0],
    };
    let (a, b) = r.bisect();
    assert_eq!((a.hi[1], b.lo[1]), (1.5, 1.5));
    // NB: depth first: the first leaf starts at the root's lower corner.
    assert_eq!(leaves[0].region.lo, root.lo);
}

/// What the proof does not cover is refused, naming it.
#[test]
fn uncovered_configs_are_refused() {
    let mut catenary = load("configs/paper.toml", &[]);
    catenary.cable.model = crate::cable::TensionModel::Catenary;
    assert!(unsupported(&catenary).unwrap().contains("catenary"));
    let mut closure = load("configs/paper.toml", &[]);
    closure.condition = crate::config::Condition::WrenchClosure;
    assert!(unsupported(&closure).unwrap().contains("wrench_closure"));
    assert!(unsupported(&load("configs/paper.toml", &[])).is_none());
    assert!(Certifier::new(&catenary).is_err());
}
