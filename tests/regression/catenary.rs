//! The catenary: a point is feasible only through catenaries that exist and balance the
//! platform, both ends of every cable within the limits, a solve that converges where
//! the straight cable's does, and no margin computed from straight cables.

use crate::cli::common::{analyze_ok, cdpr, config, fixture, VoxelMap};

const CRANE: &str = "crane-point-mass.toml";

/// The crane's cable: 4 mm diameter at a modulus of 7.4e8 Pa (N).
const CRANE_EA: f64 = 7.4e8 * std::f64::consts::PI * 0.004 * 0.004 / 4.0;

/// The crane's platform weight, 4.4 kg (N).
const CRANE_WEIGHT: f64 = 4.4 * 9.81;

fn sets(pairs: &[String]) -> Vec<String> {
    pairs
        .iter()
        .flat_map(|s| ["--set".to_string(), s.clone()])
        .collect()
}

fn crane_sets(weight: f64, extra: &[&str]) -> Vec<String> {
    let mut s = vec![
        "cable.model=\"catenary\"".to_string(),
        "cable.modulus=7.4e8".to_string(),
        format!("cable.weight_per_length={weight}"),
    ];
    s.extend(extra.iter().map(|e| e.to_string()));
    sets(&s)
}

fn run(config: &std::path::Path, args: &[String]) -> VoxelMap {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (_, csv) = analyze_ok(config, &args);
    VoxelMap::parse(&csv)
}

fn count(map: &VoxelMap, status: &str) -> usize {
    (0..map.rows.len())
        .filter(|&r| map.get(r, "status") == status)
        .count()
}

/// The end of an elastic catenary (Hooke, no reference tension) of weight `w` per
/// unstretched metre, `l0` long, pulled at its lower end by `(h, v)`: the horizontal and
/// vertical distance from that end to the other. Closed form (Irvine), written here
/// independently of the library.
fn catenary_end(w: f64, ea: f64, h: f64, v: f64, l0: f64) -> (f64, f64) {
    let vb = v + w * l0;
    let x = h * l0 / ea + h / w * ((vb / h).asinh() - (v / h).asinh());
    let z = v * l0 / ea
        + w * l0 * l0 / (2.0 * ea)
        + h / w * ((1.0 + (vb / h).powi(2)).sqrt() - (1.0 + (v / h).powi(2)).sqrt());
    (x, z)
}

/// The crane at 10 N/m (a 10 m cable weighs more than twice the platform): `pose`'s end
/// forces and unstretched lengths make catenaries that reach their pulleys and balance
/// the platform's weight, and both ends' tensions are those of these catenaries. Before,
/// a failed catenary kept the straight cable's direction and tensions.
#[test]
fn heavy_catenary_answers_are_certified_by_their_own_catenaries() {
    let w = 10.0;
    for at in ["0.5,-2,4", "-0.5,-1,3", "0,-3,5"] {
        let mut args = vec!["pose".to_string(), fixture(CRANE).display().to_string()];
        args.extend(crane_sets(w, &[]));
        args.extend(["--at".into(), at.into(), "--json".into()]);
        let out = cdpr(&args);
        out.code(0);
        let report: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
        let case = &report["load_cases"][0];
        assert_eq!(case["status"], "feasible", "at {at}: {}", case["detail"]);
        let position: Vec<f64> = serde_json::from_value(report["position"].clone()).unwrap();
        let mut force = [0.0f64; 3];
        for (cable, cat) in report["cables"]
            .as_array()
            .unwrap()
            .iter()
            .zip(case["catenary"].as_array().expect("the catenaries"))
        {
            let tangent: Vec<f64> = serde_json::from_value(cable["tangent_point"].clone()).unwrap();
            let d: Vec<f64> = (0..3).map(|i| tangent[i] - position[i]).collect();
            let span = d[0].hypot(d[1]);
            let (e_x, e_y) = (d[0] / span, d[1] / span);
            let h = cat["anchor_force"][0].as_f64().unwrap();
            let v = cat["anchor_force"][1].as_f64().unwrap();
            let l0 = cat["unstretched_length"].as_f64().unwrap();
            let (x, z) = catenary_end(w, CRANE_EA, h, v, l0);
            assert!(
                (x - span).abs() < 1e-6 && (z - d[2]).abs() < 1e-6,
                "at {at}: the catenary ends at ({x}, {z}), its pulley at ({span}, {})",
                d[2]
            );
            let (ta, tp) = (
                cat["anchor_tension"].as_f64().unwrap(),
                cat["pulley_tension"].as_f64().unwrap(),
            );
            assert!((ta - h.hypot(v)).abs() < 1e-9 * ta);
            assert!((tp - h.hypot(v + w * l0)).abs() < 1e-9 * tp);
            force[0] += h * e_x;
            force[1] += h * e_y;
            force[2] += v;
        }
        let residual = force[0]
            .abs()
            .max(force[1].abs())
            .max((force[2] - CRANE_WEIGHT).abs());
        assert!(
            residual <= 1e-6 * CRANE_WEIGHT,
            "at {at}: the pulls miss the platform's weight by {residual} N"
        );
    }
}

/// A heavier cable cannot make more points feasible, and a weight that changes every
/// tension is not answered with the weightless cable's tensions. Before, the crane had
/// 262, 0, 195 and 352 feasible points at 1, 3, 10 and 20 N/m, the last bit-identical
/// to no weight.
#[test]
fn feasible_count_does_not_grow_with_the_cable_weight() {
    let crane = fixture(CRANE);
    let weightless = run(&crane, &crane_sets(0.0, &[]));
    let mut last = count(&weightless, "feasible");
    for w in [1.0, 3.0, 10.0, 20.0] {
        let map = run(&crane, &crane_sets(w, &[]));
        let feasible = count(&map, "feasible");
        assert!(
            feasible <= last,
            "{feasible} feasible points at {w} N/m, {last} at less weight"
        );
        last = feasible;
        if w == 20.0 {
            assert!(
                feasible > 0,
                "the crane holds its platform on 20 N/m cables"
            );
            for row in (0..map.rows.len()).filter(|&r| map.feasible(r)) {
                let (t, t0) = (map.num(row, "t1"), weightless.num(row, "t1"));
                assert!(
                    t > t0 + 1.0,
                    "row {row}: {t} N at 20 N/m against {t0} N weightless"
                );
            }
        }
    }
}

/// The pulley end carries the cable's weight: both ends within the limits. Before, the
/// limits held at the anchor only (18 feasible points of the crane at 1 N/m with
/// `tension_max = 40` had a pulley end above 40 N).
#[test]
fn both_ends_of_a_catenary_hold_the_tension_limits() {
    let mut args = crane_sets(1.0, &["cable.tension_max=40"]);
    args.extend(["--columns".into(), "cable".into()]);
    let map = run(&fixture(CRANE), &args);
    let feasible: Vec<usize> = (0..map.rows.len()).filter(|&r| map.feasible(r)).collect();
    assert!(feasible.len() > 100, "{}", feasible.len());
    for row in feasible {
        for i in 1..=4 {
            let (t, tp) = (
                map.num(row, &format!("t{i}")),
                map.num(row, &format!("tp{i}")),
            );
            assert!(tp > t, "row {row}: the pulley end is above the anchor");
            assert!(tp <= 40.0 * (1.0 + 1e-6), "row {row}: pulley end {tp} N");
        }
    }
}

/// The paper robot at `tension_min = 1` and 4 N/m: a cable whose anchor is above its
/// pulley needs at least `1 + w * drop` at the anchor for its pulley end to hold 1 N.
/// Every feasible point's pulley ends are at 1 N or more, and their catenaries exist
/// (the sag is reported).
#[test]
fn a_cable_above_its_pulley_holds_the_lower_limit_at_its_pulley_end() {
    let mut args = sets(&[
        "cable.model=\"catenary\"".into(),
        "cable.weight_per_length=4".into(),
        "cable.tension_min=1".into(),
    ]);
    args.extend(["--columns".into(), "cable".into()]);
    let map = run(&config("paper.toml"), &args);
    let n = map.cables();
    let feasible: Vec<usize> = (0..map.rows.len()).filter(|&r| map.feasible(r)).collect();
    assert!(feasible.len() > 300, "{}", feasible.len());
    let mut below = 0;
    for &row in &feasible {
        for i in 1..=n {
            let (t, tp) = (
                map.num(row, &format!("t{i}")),
                map.num(row, &format!("tp{i}")),
            );
            assert!(tp >= 1.0 - 1e-6 && t >= 1.0 - 1e-6, "row {row}: {t} {tp}");
            assert!(map.num(row, &format!("sag{i}")) > 0.0, "row {row}");
            below += usize::from(tp < t);
        }
    }
    assert!(below > 0, "some pulleys are below their anchors");
}

/// Where the straight cable is feasible, the catenary's solve converges: the paper robot
/// at 0.2 N/m decides every point (before, 5 of its 343 points were `solver_error`:
/// the fixed point stopped at 50 iterations), and CoGiRo (modulus 1e11) at 1 N/m
/// decides all but a handful of its 3336 straight-feasible points (before, 23 were lost).
#[test]
fn catenary_solve_converges_where_the_straight_cable_is_feasible() {
    let paper = run(
        &config("paper.toml"),
        &sets(&[
            "cable.model=\"catenary\"".into(),
            "cable.weight_per_length=0.2".into(),
        ]),
    );
    assert_eq!(count(&paper, "solver_error"), 0);
    let straight = run(
        &config("paper.toml"),
        &sets(&["cable.model=\"linear\"".into()]),
    );
    assert_eq!(count(&paper, "feasible"), count(&straight, "feasible"));
    let cogiro_sets = |model: &str, w: &str| {
        sets(&[
            format!("cable.model=\"{model}\""),
            "cable.modulus=1e11".into(),
            format!("cable.weight_per_length={w}"),
        ])
    };
    let cat = run(&config("cogiro.toml"), &cogiro_sets("catenary", "1"));
    let lin = run(&config("cogiro.toml"), &cogiro_sets("linear", "0"));
    let lost = (0..lin.rows.len())
        .filter(|&r| lin.feasible(r) && cat.get(r, "status") == "solver_error")
        .count();
    assert!(lost <= 2, "{lost} straight-feasible points undecided");
}

/// `--columns margin` under the catenary with a weight is refused (exit 2) rather than
/// computed from the straight cables (before, 12 infeasible points of the paper grid at
/// 5 N/m had a positive margin).
#[test]
fn margin_under_the_catenary_is_refused() {
    let mut args = vec![
        "analyze".to_string(),
        config("paper.toml").display().to_string(),
    ];
    args.extend(sets(&[
        "cable.model=\"catenary\"".into(),
        "cable.weight_per_length=5".into(),
    ]));
    args.extend(["--columns".into(), "margin".into(), "-o".into(), "-".into()]);
    cdpr(&args).code(2).no_panic().stderr_has(&[
        "--columns margin",
        "catenary",
        "weight_per_length",
    ]);
}
