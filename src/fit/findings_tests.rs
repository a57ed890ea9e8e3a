//! Findings, not parameters at their bounds: a planar robot whose encoder scales are
//! 6 % off and whose pulleys sit 5 cm from their declared points (outside the old
//! 5 % and 1 cm ranges), with one drifting cable, recovered within 3 standard errors
//! under the default calibration; held at a stated narrower range, the table and the
//! report say what the data asks for instead.

use super::settings::FitSettings;
use super::trust_tests::{fit, measure, near, step, PLANAR};

/// The truth: 6 % scales, 5 cm in-plane pulley shifts, cable C drifting 20 um/s, a
/// smooth motion at 20 Hz in the plane y = 0.
const TRUTH: &str = r#"
path = "smooth"
time_step = 0.05
length_scale = { A = 0.06, B = -0.06, C = 0.06, D = -0.06 }
pulley_position = { A = [0.05, 0.0, 0.0], B = [0.0, 0.0, 0.05], C = [-0.05, 0.0, 0.0], D = [0.0, 0.0, -0.05] }
"#;

const SCALES: [(&str, f64); 4] = [("A", 0.06), ("B", -0.06), ("C", 0.06), ("D", -0.06)];

fn planar(drift: bool) -> String {
    let effects = if drift {
        format!("{TRUTH}drift = {{ C = 2e-5 }}\n")
    } else {
        TRUTH.to_string()
    };
    measure(PLANAR, &effects, 5, 600, 1e-4)
}

#[test]
fn six_percent_scales_and_five_cm_pulley_shifts_are_findings() {
    let out = fit("findings", PLANAR, &planar(true), &FitSettings::default());
    for (c, s) in SCALES {
        near(&out, "length_scale", c, s, 3.0);
    }
    for (p, truth) in [
        ("A.x", 0.05),
        ("A.z", 0.0),
        ("B.x", 0.0),
        ("B.z", 0.05),
        ("C.x", -0.05),
        ("C.z", 0.0),
        ("D.x", 0.0),
        ("D.z", -0.05),
    ] {
        near(&out, "pulley_position", p, truth, 3.0);
    }
    for (c, d) in [("A", 0.0), ("B", 0.0), ("C", 2e-5), ("D", 0.0)] {
        near(&out, "drift", c, d, 3.0);
    }
    for s in out.steps.iter().filter(|s| s.removed.is_none()) {
        assert!(
            s.is_finding(),
            "{}: {:?}\n{}",
            s.effect,
            s.at_bound,
            out.table
        );
        assert!(s.parameters.iter().all(|p| !p.at_bound));
    }
    // Every kept parameter says whether it is at a bound.
    for s in out.report["steps"].as_array().unwrap() {
        for (name, p) in s["parameters"].as_object().unwrap() {
            assert_eq!(p["at_bound"], false, "{name}: {p}");
        }
    }
    assert!(!out.table.contains("[at bound]"), "{}", out.table);
    // The defaults used, as documented (docs/fit.md): a scale known to 5 %, range 3 sigma.
    let cal = &out.report["calibration"]["length_scale"];
    assert_eq!(cal["sigma"], 0.05, "{cal}");
    let hi = cal["range"][1].as_f64().unwrap();
    assert!((hi - 0.15).abs() < 1e-12, "{cal}");
    assert_eq!(cal["stated"], false, "{cal}");
}

#[test]
fn no_drift_is_found_where_there_is_none() {
    let out = fit(
        "findings-nodrift",
        PLANAR,
        &planar(false),
        &FitSettings::default(),
    );
    assert!(step(&out, "drift").is_none(), "{}", out.table);
    for (c, s) in SCALES {
        near(&out, "length_scale", c, s, 3.0);
    }
}

#[test]
fn a_scale_held_at_a_stated_range_says_what_the_data_asks_for() {
    // Held at the old default range of +-5 %: the 6 % the data asks for is held at
    // 5 %, the step is not a finding, and the table and report give the value of the
    // same model fitted without that range.
    let told = FitSettings {
        bounds: vec![("length_scale".into(), (-0.05, 0.05))],
        ..Default::default()
    };
    let out = fit("findings-bound", PLANAR, &planar(true), &told);
    let s = step(&out, "length_scale").expect("length_scale kept");
    assert!(!s.is_finding(), "{}", out.table);
    assert_eq!(s.bounded.len(), 4, "{:?}\n{}", s.bounded, out.table);
    for b in &s.bounded {
        let truth = SCALES.iter().find(|(c, _)| *c == b.name).unwrap().1;
        assert!((b.bound.abs() - 0.05).abs() < 1e-12, "{b:?}");
        assert!(
            (b.unbounded - truth).abs() < 3.0 * b.unbounded_stderr,
            "{b:?}, truth {truth}\n{}",
            out.table
        );
        assert!(s.parameters.iter().any(|p| p.name == b.name && p.at_bound));
    }
    assert!(
        out.table
            .contains("length_scale: at a bound, a fit and not a finding: A held at"),
        "{}",
        out.table
    );
    assert!(out.table.contains("without the bound"), "{}", out.table);
    let json = out.report["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["effect"] == "length_scale")
        .unwrap()
        .clone();
    assert_eq!(json["finding"], false);
    assert_eq!(json["bounded"].as_array().map(Vec::len), Some(4), "{json}");
    assert_eq!(json["parameters"]["A"]["at_bound"], true, "{json}");
    // A stated range replaces the calibration's, which the report still lists.
    let cal = &out.report["calibration"]["length_scale"];
    assert_eq!(cal["stated"], false, "{cal}");
}

#[test]
fn the_default_output_is_one_page_and_says_each_combination_once() {
    // Scales stated to 1 %: pulley shifts and the frame then trade against each other
    // in combinations the data cannot determine, each touching several steps.
    let told = FitSettings {
        calibration: vec![("length_scale".into(), 0.01)],
        ..Default::default()
    };
    let out = fit("findings-page", PLANAR, &planar(true), &told);
    let kept: Vec<&super::Step> = out.steps.iter().filter(|s| s.removed.is_none()).collect();
    let mut combos: Vec<&String> = kept.iter().flat_map(|s| &s.undetermined).collect();
    let touching = combos.len();
    combos.sort();
    combos.dedup();
    assert!(
        touching > combos.len(),
        "no combination touches two steps: {touching}\n{}",
        out.details
    );
    // In the details each combination is one line, naming the steps it touches.
    for c in &combos {
        assert_eq!(
            out.details.matches(c.as_str()).count(),
            1,
            "{c}\n{}",
            out.details
        );
    }
    // On the page: one line for all of them, none of the combinations themselves.
    let lines: Vec<&str> = out.table.lines().collect();
    let said: Vec<&&str> = lines
        .iter()
        .filter(|l| l.contains("the data cannot determine"))
        .collect();
    assert_eq!(said.len(), 1, "{}", out.table);
    assert!(said[0].contains(&format!("{} parameter combination", combos.len())));
    assert!(combos.iter().all(|c| !out.table.contains(c.as_str())));
    assert!(!out.table.contains(" vs ("), "{}", out.table);
    // The table's rows (header, declared, steps, final) and at most a line per group.
    assert!(
        lines.len() <= out.steps.len() + 12,
        "{} lines:\n{}",
        lines.len(),
        out.table
    );
}

/// The planar robot on a smooth path at 20 Hz, its lengths computed exactly (straight
/// cables to a point mass): cable `i` read `lags[i]` s late and `backlash[i]` m off in
/// the direction it moves (the sign of its exact length rate), with 0.1 mm noise.
fn lagging(lags: [f64; 4], backlash: [f64; 4]) -> String {
    let pulleys = [[-1.0, 2.0], [1.0, 2.0], [-0.5, 2.2], [0.5, 2.2]];
    let at = |t: f64| {
        let w = std::f64::consts::TAU;
        (
            0.3 * (w * t / 7.3).sin(),
            1.0 + 0.3 * (w * t / 4.1 + 0.5).sin(),
        )
    };
    let length = |i: usize, t: f64| {
        let (x, z) = at(t);
        ((pulleys[i][0] - x).powi(2) + (pulleys[i][1] - z).powi(2)).sqrt()
    };
    let mut rng = crate::random::SplitMix64::new(7);
    let mut csv = String::from("x,y,z,time,l1,l2,l3,l4\n");
    for k in 0..600 {
        let t = 0.05 * k as f64;
        let (x, z) = at(t);
        csv.push_str(&format!("{x},0,{z},{t}"));
        for i in 0..4 {
            let rate = (length(i, t + 1e-6) - length(i, t - 1e-6)) / 2e-6;
            let l = length(i, t - lags[i]) + backlash[i] * rate.signum() + 1e-4 * rng.normal();
            csv.push_str(&format!(",{l}"));
        }
        csv.push('\n');
    }
    csv
}

#[test]
fn a_lagging_cable_and_a_backlash_are_recovered_and_not_found_where_absent() {
    let only = FitSettings {
        only: Some(vec!["cable_lag".into(), "direction_offset".into()]),
        ..Default::default()
    };
    let lags = [0.04, 0.0, 0.0, -0.02];
    let backlash = [0.0, 2e-3, 0.0, 0.0];
    let out = fit("findings-lag", PLANAR, &lagging(lags, backlash), &only);
    for (c, (l, b)) in ["A", "B", "C", "D"].iter().zip(lags.iter().zip(backlash)) {
        near(&out, "cable_lag", c, *l, 3.0);
        near(&out, "direction_offset", c, b, 3.0);
    }
    // Neither is found in data without them (the whole library tried).
    let out = fit(
        "findings-nolag",
        PLANAR,
        &lagging([0.0; 4], [0.0; 4]),
        &FitSettings::default(),
    );
    for e in ["cable_lag", "direction_offset", "time_lag"] {
        assert!(step(&out, e).is_none(), "{e}\n{}", out.table);
    }
}

#[test]
fn simulate_makes_a_lagging_cable_and_a_backlash_that_fit_recovers() {
    let effects = "path = \"smooth\"\ntime_step = 0.05\ncable_lag = { A = 0.04, D = -0.02 }\ndirection_offset = { B = 0.002 }\n";
    let csv = measure(PLANAR, effects, 9, 600, 1e-4);
    let only = FitSettings {
        only: Some(vec!["cable_lag".into(), "direction_offset".into()]),
        ..Default::default()
    };
    let out = fit("findings-simlag", PLANAR, &csv, &only);
    for (c, l, b) in [
        ("A", 0.04, 0.0),
        ("B", 0.0, 0.002),
        ("C", 0.0, 0.0),
        ("D", -0.02, 0.0),
    ] {
        near(&out, "cable_lag", c, l, 3.0);
        near(&out, "direction_offset", c, b, 3.0);
    }
}
