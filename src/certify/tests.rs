use super::*;
use crate::kinematics::{structure_matrix_only, Pose};
use crate::margin::MarginEvaluator;
use crate::random::SplitMix64;
use crate::workspace::Analysis;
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
