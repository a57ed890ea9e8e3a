//! `trajectory` checked against second computations: `analyze` at the same points for a
//! platform at rest, `pose` with each sample's motion as its load case, the inverse
//! kinematics for the lengths and their finite differences for the cable speeds; and
//! its refusals of a broken path file.

use crate::cli::common::{analyze_ok, cdpr, config, tempdir, VoxelMap};
use std::fmt::Write as _;
use std::path::Path;

/// Runs `trajectory CONFIG PATH -o <dir>/out.csv EXTRA...`, asserts exit 0, and returns
/// standard error and the output parsed.
#[track_caller]
fn trajectory_ok(dir: &Path, config: &Path, path: &Path, extra: &[&str]) -> (String, VoxelMap) {
    let out = dir.join("out.csv");
    let mut args = vec![
        "trajectory".to_string(),
        config.display().to_string(),
        path.display().to_string(),
        "-o".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let outcome = cdpr(&args);
    outcome.code(0).no_panic();
    let text = std::fs::read_to_string(&out).expect("the output was written");
    (outcome.stderr.clone(), VoxelMap::parse(&text))
}

/// A helix about the z axis: radius `r`, angular rate `w` (rad/s), rise `c` (m/s); the
/// platform turns with it (yaw = `k` times the phase plus `b t^2`). Position, velocity and
/// acceleration at time `t`, and yaw with its rate and acceleration.
fn helix(t: f64) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
    let (r, w, c, z0, k) = (0.2, std::f64::consts::PI, 0.1, 0.3, 0.01);
    // NB: the paper robot holds only small turns; the quadratic term gives an
    // angular acceleration.
    let b = 0.005;
    let (s, co) = (w * t).sin_cos();
    (
        [r * co, r * s, z0 + c * t],
        [-r * w * s, r * w * co, c],
        [-r * w * w * co, -r * w * w * s, 0.0],
        [k * w * t + b * t * t, k * w + 2.0 * b * t, 2.0 * b],
    )
}

/// Parses the `"tensions"` numbers (and unstretched lengths) of one load case of
/// `pose --json`.
fn pose_case(json: &str, case: &str) -> (String, Vec<f64>, Vec<f64>) {
    let v: serde_json::Value = serde_json::from_str(json).expect("pose --json is JSON");
    let c = v["load_cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == case)
        .unwrap_or_else(|| panic!("no load case {case} in {json}"));
    let tensions = c["tensions"]
        .as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap()).collect())
        .unwrap_or_default();
    let lengths = c["cable"]["cables"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|x| x["unstretched_length"].as_f64().unwrap())
                .collect()
        })
        .unwrap_or_default();
    (c["status"].as_str().unwrap().to_string(), tensions, lengths)
}

/// A platform at rest (every derivative given as zero) at the points of a grid gets
/// the verdicts, tensions and commanded lengths `analyze` writes there, bit for bit.
#[test]
fn static_trajectory_equals_analyze_bit_for_bit() {
    let dir = tempdir();
    let grid = [
        "--set",
        "grid.x=[-0.3, 0.3]",
        "--set",
        "grid.y=[-0.1, 0.2]",
        "--set",
        "grid.z=[0.1, 0.7]",
        "--set",
        "grid.step=0.1",
        // NB: a platform at rest needs up to 22.7 N here (7.5 N at the mean point): this
        // limit puts the workspace's boundary inside the grid.
        "--set",
        "cable.tension_max=7.5",
    ];
    let mut extra = grid.to_vec();
    extra.extend(["--accel", "0,0,0", "--columns", "cable"]);
    let (_, csv) = analyze_ok(&config("paper.toml"), &extra);
    let map = VoxelMap::parse(&csv);
    let n = map.cables();
    assert_eq!(n, 8);
    let mut path =
        String::from("time,x,y,z,roll,pitch,yaw,vx,vy,vz,ax,ay,az,wx,wy,wz,alphax,alphay,alphaz\n");
    for r in 0..map.rows.len() {
        let p = [map.get(r, "x"), map.get(r, "y"), map.get(r, "z")];
        writeln!(
            path,
            "{r},{},{},{},0,0,0,0,0,0,0,0,0,0,0,0,0,0,0",
            p[0], p[1], p[2]
        )
        .unwrap();
    }
    let file = dir.path().join("rest.csv");
    std::fs::write(&file, path).unwrap();
    let (_, traj) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &grid);
    assert_eq!(traj.rows.len(), map.rows.len());
    let (mut feasible, mut infeasible) = (0, 0);
    for r in 0..map.rows.len() {
        assert_eq!(traj.get(r, "status"), map.get(r, "status"), "row {r}");
        assert_eq!(traj.feasible(r), map.feasible(r), "row {r}");
        if !map.feasible(r) {
            infeasible += 1;
            continue;
        }
        feasible += 1;
        for i in 1..=n {
            for col in [format!("t{i}"), format!("l{i}")] {
                assert_eq!(
                    traj.num(r, &col).to_bits(),
                    map.num(r, &col).to_bits(),
                    "row {r} column {col}: {} vs {}",
                    traj.get(r, &col),
                    map.get(r, &col)
                );
            }
            assert_eq!(traj.num(r, &format!("ldot{i}")), 0.0);
        }
    }
    // NB: the grid crosses the workspace's boundary, so both verdicts are compared.
    assert!(feasible > 10 && infeasible > 10, "{feasible} {infeasible}");
}

/// A turning helix with its analytic velocity, acceleration, angular velocity and
/// angular acceleration given: each sample's tensions and commanded lengths are those
/// of `pose` at that orientation with that motion as its load case.
#[test]
fn helix_with_analytic_motion_equals_pose_per_sample() {
    let dir = tempdir();
    let mut path =
        String::from("time,x,y,z,roll,pitch,yaw,vx,vy,vz,ax,ay,az,wx,wy,wz,alphax,alphay,alphaz\n");
    let times = [0.0, 0.3, 0.55, 0.9, 1.4];
    for &t in &times {
        let (p, v, a, q) = helix(t);
        writeln!(
            path,
            "{t:?},{:?},{:?},{:?},0,0,{:?},{:?},{:?},{:?},{:?},{:?},{:?},0,0,{:?},0,0,{:?}",
            p[0], p[1], p[2], q[0], v[0], v[1], v[2], a[0], a[1], a[2], q[1], q[2]
        )
        .unwrap();
    }
    let file = dir.path().join("helix.csv");
    std::fs::write(&file, path).unwrap();
    let (_, traj) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &[]);
    let mut compared = 0;
    for (r, &t) in times.iter().enumerate() {
        let (p, _, a, q) = helix(t);
        let sets = [
            format!("platform.orientation=[0.0, 0.0, {:?}]", q[0]),
            format!(
                "load_cases.x10.acceleration=[{:?}, {:?}, {:?}]",
                a[0], a[1], a[2]
            ),
            format!("load_cases.x10.angular_velocity=[0.0, 0.0, {:?}]", q[1]),
            format!("load_cases.x10.angular_acceleration=[0.0, 0.0, {:?}]", q[2]),
        ];
        let at = format!("{:?},{:?},{:?}", p[0], p[1], p[2]);
        let mut args = vec![
            "pose".to_string(),
            config("paper.toml").display().to_string(),
            "--at".into(),
            at,
            "--json".into(),
        ];
        for s in sets {
            args.extend(["--set".to_string(), s]);
        }
        let out = cdpr(&args);
        out.code(0);
        let (status, tensions, lengths) = pose_case(&out.stdout, "x10");
        assert_eq!(traj.get(r, "status"), status, "t = {t}");
        if status != "feasible" {
            continue;
        }
        compared += 1;
        for i in 0..8 {
            let c = format!("t{}", i + 1);
            assert_eq!(traj.num(r, &c), tensions[i], "t = {t}, {c}");
            let c = format!("l{}", i + 1);
            assert_eq!(traj.num(r, &c), lengths[i], "t = {t}, {c}");
        }
    }
    assert!(compared >= 4, "{compared} feasible samples compared");
}

/// Under a rigid cable the commanded lengths are the inverse kinematics' lengths, and
/// the cable speeds are their rates: the central difference of neighbouring samples'
/// lengths agrees with the speed written to O(h^2).
#[test]
fn cable_speeds_are_the_rates_of_the_lengths() {
    let dir = tempdir();
    let h = 1e-3;
    let mut path = String::from("time,x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz\n");
    let n = 201;
    for k in 0..n {
        let t = k as f64 * h;
        let (p, v, _, q) = helix(t);
        writeln!(
            path,
            "{t:?},{:?},{:?},{:?},0,0,{:?},{:?},{:?},{:?},0,0,{:?}",
            p[0], p[1], p[2], q[0], v[0], v[1], v[2], q[1]
        )
        .unwrap();
    }
    let file = dir.path().join("helix.csv");
    std::fs::write(&file, path).unwrap();
    let rigid = ["--set", "cable.model=\"rigid\""];
    let (_, traj) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &rigid);
    let mut worst = 0.0f64;
    for r in 1..n - 1 {
        for i in 1..=8 {
            let c = format!("l{i}");
            let diff = (traj.num(r + 1, &c) - traj.num(r - 1, &c)) / (2.0 * h);
            let speed = traj.num(r, &format!("ldot{i}"));
            worst = worst.max((diff - speed).abs());
        }
    }
    // NB: the speeds reach about 0.6 m/s; the difference's error is h^2 L''' / 6,
    // a few 1e-7 m/s here, far below a wrong sign or a missing rotation term.
    assert!(worst < 1e-5, "largest difference {worst:e} m/s");
    // The lengths are the inverse kinematics' (pose's geometric lengths).
    let (p, ..) = helix(0.1);
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        &format!("{:?},{:?},{:?}", p[0], p[1], p[2]),
        "--json",
        "--set",
        &format!("platform.orientation=[0.0, 0.0, {:?}]", helix(0.1).3[0]),
    ]);
    out.code(0);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    let row = traj.find(p).expect("the sample at t = 0.1");
    for (i, c) in v["cables"].as_array().unwrap().iter().enumerate() {
        let want = c["length"].as_f64().unwrap();
        let got = traj.num(row, &format!("l{}", i + 1));
        assert!((got - want).abs() < 1e-12, "l{}: {got} vs {want}", i + 1);
    }
}

/// A broken path file is refused with its file, line and column, exit 2, and no
/// output is left behind (an existing one is not touched).
#[test]
fn broken_path_files_name_line_and_column() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "before\n").unwrap();
    let cases = [
        (
            "time,x,y,z\n0,0.1,0,0.3\n0.5,0.1,0,0.3\n0.5,0.1,0,0.3\n",
            "back.csv:4: column `time`",
            "strictly increasing",
        ),
        (
            "time,x,y,z\n0,0.1,0,0.3\n1,NaN,0,0.3\n",
            "nan.csv:3: column `x`",
            "not finite",
        ),
        (
            "time,x,y,z,vx,vy\n0,0.1,0,0.3,0,0\n",
            "short.csv:1: column `vz`",
            "missing",
        ),
        ("time,x,z\n0,0.1,0.3\n", "noy.csv:1: column `y`", "missing"),
        (
            "time,x,y,z,speed\n0,0.1,0,0.3,1\n",
            "extra.csv:1: column `speed`",
            "not a trajectory column",
        ),
    ];
    let names = ["back.csv", "nan.csv", "short.csv", "noy.csv", "extra.csv"];
    for ((text, place, why), name) in cases.iter().zip(names) {
        let file = dir.path().join(name);
        std::fs::write(&file, text).unwrap();
        let o = cdpr([
            "trajectory",
            config("paper.toml").to_str().unwrap(),
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        o.code(2).no_panic().stderr_has(&[place, why]);
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "before\n", "{name}");
    }
}

/// The verdicts do not depend on the distribution: over a static path across the
/// workspace's boundary every method gives `analyze`'s verdicts; a closed form that
/// finds no tensions says `distribution_failed` beside the certified `feasible`;
/// min_max's largest tension and min_sum's sum never exceed min_norm's; every
/// tension is within the limits.
#[test]
fn distributions_keep_the_verdicts_and_order_as_their_objectives_say() {
    let dir = tempdir();
    let mut path =
        String::from("time,x,y,z,roll,pitch,yaw,vx,vy,vz,ax,ay,az,wx,wy,wz,alphax,alphay,alphaz\n");
    let mut k = 0;
    for x in [-0.3, -0.15, 0.0, 0.15, 0.3] {
        for z in [0.1, 0.3, 0.5, 0.7] {
            writeln!(path, "{k},{x},0.1,{z},0,0,0,0,0,0,1,0,0,0,0,0,0,0,0").unwrap();
            k += 1;
        }
    }
    let file = dir.path().join("rest.csv");
    std::fs::write(&file, path).unwrap();
    let limit = ["--set", "cable.tension_max=7.5"];
    let run = |d: &str| {
        let mut extra = limit.to_vec();
        extra.extend(["--distribution", d]);
        trajectory_ok(dir.path(), &config("paper.toml"), &file, &extra).1
    };
    let norm = run("min_norm");
    let mut extra = limit.to_vec();
    extra.extend(["--distribution", "closed_form"]);
    let (stderr, _) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &extra);
    // NB: the summary says where and why the closed form failed.
    assert!(
        stderr.contains("distribution_failed), the first at t = "),
        "{stderr}"
    );
    assert!(stderr.contains("closed form: cable "), "{stderr}");
    let n = 8;
    let tensions = |m: &VoxelMap, r: usize| -> Vec<f64> {
        (1..=n).map(|i| m.num(r, &format!("t{i}"))).collect()
    };
    let (mut feasible, mut failed) = (0, 0);
    for d in [
        "weighted",
        "min_max",
        "min_sum",
        "closed_form",
        "improved_closed_form",
        "puncture",
        "dykstra",
    ] {
        let m = run(d);
        for r in 0..norm.rows.len() {
            assert_eq!(m.feasible(r), norm.feasible(r), "{d}, row {r}");
            let status = m.get(r, "status");
            if !norm.feasible(r) {
                assert_eq!(status, norm.get(r, "status"), "{d}, row {r}");
                continue;
            }
            feasible += 1;
            if status == "distribution_failed" {
                assert!(
                    d.contains("closed_form") || d == "puncture",
                    "{d} failed at row {r}"
                );
                assert_eq!(m.get(r, "t1"), "");
                failed += 1;
                continue;
            }
            assert_eq!(status, "feasible");
            let t = tensions(&m, r);
            assert!(
                t.iter().all(|&x| (0.0..=7.5).contains(&x)),
                "{d}, row {r}: {t:?}"
            );
            let tn = tensions(&norm, r);
            let largest = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
            if d == "min_max" {
                assert!(largest(&t) <= largest(&tn) * (1.0 + 1e-9), "row {r}");
            }
            if d == "min_sum" {
                let (s, sn) = (t.iter().sum::<f64>(), tn.iter().sum::<f64>());
                assert!(s <= sn * (1.0 + 1e-9), "row {r}: {s} > {sn}");
            }
        }
    }
    assert!(
        feasible > 0 && failed > 0,
        "{feasible} feasible, {failed} failed"
    );
    assert!(norm.feasible_count() < norm.rows.len());
}

/// A rest-to-rest move too fast for its tension limit: both samples are at rest and
/// feasible, so a sampled check passes; `--between` finds the infeasible stretch
/// inside, and `pose` at the time it names, with the minimum-jerk motion there (the
/// quintic through two rests), confirms it.
#[test]
fn between_finds_an_infeasible_stretch_the_samples_step_over() {
    let dir = tempdir();
    let (x0, d, duration) = (-0.1, 0.2, 0.3);
    let file = dir.path().join("move.csv");
    std::fs::write(
        &file,
        format!(
            "time,x,y,z,vx,vy,vz,ax,ay,az\n0,{x0},0,0.4,0,0,0,0,0,0\n{duration},{},0,0.4,0,0,0,0,0,0\n",
            x0 + d
        ),
    )
    .unwrap();
    let limit = ["--set", "cable.tension_max=5"];
    let (_, sampled) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &limit);
    assert_eq!(sampled.feasible_count(), 2, "both rests are feasible");
    let mut extra = limit.to_vec();
    let summary = dir.path().join("summary.json");
    extra.extend(["--between", "0.5", "--summary", summary.to_str().unwrap()]);
    let (stderr, checked) = trajectory_ok(dir.path(), &config("paper.toml"), &file, &extra);
    assert!(stderr.contains("1 segments not feasible"), "{stderr}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let at = s["first_infeasible_between"]
        .as_f64()
        .expect("a time inside the segment");
    assert!(at > 0.0 && at < duration, "{at}");
    assert_eq!(checked.num(0, "segment_infeasible_at"), at);
    // Minimum jerk: x = x0 + d (10 s^3 - 15 s^4 + 6 s^5), s = t / T.
    let u = at / duration;
    let x = x0 + d * (10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5));
    let a = d / (duration * duration) * (60.0 * u - 180.0 * u * u + 120.0 * u.powi(3));
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        &format!("{x:?},0,0.4"),
        "--accel",
        &format!("{a:?},0,0"),
        "--set",
        "cable.tension_max=5",
        "--json",
    ]);
    out.code(0);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(v["load_cases"][0]["status"], "infeasible", "{}", out.stdout);
}

/// `pose --distribution`: the verdict stays the certified one. At a pose whose
/// min_norm tensions reach 4.641 N, a limit of 4.65 N leaves tensions but not the closed
/// form's (its cable 4 would need 4.672 N): `distribution_failed`, still feasible;
/// min_max's largest tension is at most min_norm's; a reference tension without
/// `weighted` is refused.
#[test]
fn pose_distribution_keeps_the_verdict() {
    let paper = config("paper.toml").display().to_string();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "pose",
            paper.as_str(),
            "--at",
            "0.2,0,0.3",
            "--accel",
            "0,0,0",
            "--json",
            "--set",
            "cable.tension_max=4.65",
        ];
        args.extend(extra);
        let out = cdpr(&args);
        out.code(0);
        serde_json::from_str(&out.stdout).unwrap()
    };
    let largest = |v: &serde_json::Value| {
        v["load_cases"][0]["tensions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .fold(f64::MIN, f64::max)
    };
    let norm = run(&[]);
    assert_eq!(norm["feasible"], true);
    let cf = run(&["--distribution", "closed_form"]);
    assert_eq!(cf["feasible"], true);
    let case = &cf["load_cases"][0];
    assert_eq!(case["status"], "distribution_failed");
    assert!(case["tensions"].is_null());
    assert!(
        case["detail"].as_str().unwrap().contains("cable 4"),
        "{case}"
    );
    let mm = run(&["--distribution", "min_max"]);
    assert_eq!(mm["load_cases"][0]["status"], "feasible");
    assert!(largest(&mm) <= largest(&norm) * (1.0 + 1e-9));
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "0.2,0,0.3",
        "--reference-tension",
        "3",
    ]);
    out.code(2).stderr_has(&["--reference-tension", "weighted"]);
}

/// Decodes a PNG into (width, height, RGB bytes).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    buf.truncate(frame.buffer_size());
    (frame.width, frame.height, buf)
}

/// `--plot`: a platform at rest whose samples 5 to 9 of 0..=14 accelerate along x
/// at 500 m/s^2 (far beyond what a 5 N limit allows) gets a picture of the default
/// size with one shaded band, around those samples' times; the same path without the
/// acceleration has no shade. A name that is not a picture is refused, exit 2, and
/// nothing is written.
#[test]
fn plot_shades_the_infeasible_stretch() {
    use cdpr_wfw::plot::trajectory::SHADE_INFEASIBLE;
    let dir = tempdir();
    let write_path = |name: &str, az: f64| {
        let mut text = String::from("time,x,y,z,vx,vy,vz,ax,ay,az\n");
        for k in 0..=14 {
            let a = if (5..=9).contains(&k) { az } else { 0.0 };
            writeln!(text, "{},0,0,0.3,0,0,0,{a},0,0", k as f64 * 0.1).unwrap();
        }
        let file = dir.path().join(name);
        std::fs::write(&file, text).unwrap();
        file
    };
    let shade_columns = |path: &Path, expect_feasible: usize| {
        let png = dir.path().join("t.png");
        let p = png.to_str().unwrap();
        let (_, map) = trajectory_ok(
            dir.path(),
            &config("paper.toml"),
            path,
            &["--plot", p, "--set", "cable.tension_max=5"],
        );
        assert_eq!(map.feasible_count(), expect_feasible);
        let (w, h, rgb) = decode_png(&std::fs::read(&png).unwrap());
        assert_eq!((w, h), (1000, 800));
        let shade = [SHADE_INFEASIBLE.0, SHADE_INFEASIBLE.1, SHADE_INFEASIBLE.2];
        // The columns holding more than 200 pixels of the shade (the key's swatch is
        // 16 px tall).
        (0..w as usize)
            .filter(|&x| {
                (0..h as usize)
                    .filter(|&y| rgb[3 * (y * w as usize + x)..][..3] == shade)
                    .count()
                    > 200
            })
            .collect::<Vec<usize>>()
    };
    let bad = shade_columns(&write_path("bad.csv", 500.0), 10);
    assert!(!bad.is_empty(), "no shaded band");
    assert!(
        bad.windows(2).all(|p| p[1] == p[0] + 1),
        "one band: {bad:?}"
    );
    // Samples 5 to 9 stand for 0.45 s to 0.95 s of 1.4 s: the band covers about
    // 5/14 of the time axis, which takes most of the width.
    let (lo, hi) = (bad[0] as f64, *bad.last().unwrap() as f64);
    assert!(
        hi - lo > 0.25 * 1000.0 && hi - lo < 5.0 / 14.0 * 1000.0,
        "{lo}..{hi}"
    );
    let good = shade_columns(&write_path("good.csv", 0.0), 15);
    assert!(good.is_empty(), "{good:?}");

    let out = cdpr([
        "trajectory",
        config("paper.toml").to_str().unwrap(),
        dir.path().join("good.csv").to_str().unwrap(),
        "-o",
        dir.path().join("x.csv").to_str().unwrap(),
        "--plot",
        dir.path().join("t.jpg").to_str().unwrap(),
    ]);
    out.code(2).no_panic();
    assert!(
        out.stderr.contains("plot") && out.stderr.contains(".png"),
        "{}",
        out.stderr
    );
    assert!(!dir.path().join("x.csv").exists() && !dir.path().join("t.jpg").exists());
}
