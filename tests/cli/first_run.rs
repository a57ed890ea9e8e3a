//! What a newcomer sees on a first run: the paper's config quiet, one line about a DMA
//! table that disagrees with itself (and only when an elastic model reads it), the same
//! diagnosis under `--strict`, and advice for robots of fewer than 7 cables.

use super::common::{analyze, analyze_ok, config, fixture, paper_run, tempdir, VoxelMap};
use std::path::PathBuf;

/// `configs/paper.toml` with its `dma_known_inconsistent` mark removed and `edit`
/// applied, written to a temporary directory.
fn unmarked_paper(dir: &tempfile::TempDir, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let mark = "dma_known_inconsistent = \"phase\"\n";
    assert!(
        text.contains(mark),
        "paper.toml marks its known inconsistency"
    );
    let path = dir.path().join("unmarked.toml");
    std::fs::write(&path, edit(text.replace(mark, ""))).unwrap();
    path
}

fn warning_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("warning"))
        .collect()
}

#[test]
fn paper_config_prints_only_the_summary() {
    let run = paper_run();
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line, the summary:\n{}", run.stderr);
    assert!(lines[0].starts_with("343 points, "), "{}", run.stderr);
}

#[test]
fn unmarked_dma_table_warns_once_in_one_line() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, _) = analyze_ok(&path, &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    let w = warnings[0];
    for needle in [
        "rows 1, 2, 3, 4",
        "the phase column agrees with neither storage_modulus nor loss_factor",
        "cable.dma_known_inconsistent = \"phase\"",
    ] {
        assert!(w.contains(needle), "{needle:?} not in {w:?}");
    }
    assert!(w.len() < 300, "one short line, got {} characters", w.len());
    assert_eq!(
        out.stderr.lines().count(),
        2,
        "warning + summary:\n{}",
        out.stderr
    );
}

#[test]
fn dma_table_unused_by_a_rigid_cable_is_not_warned() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, _) = analyze_ok(&path, &["--set", "cable.model=\"rigid\""]);
    assert!(warning_lines(&out.stderr).is_empty(), "{}", out.stderr);
    let (strict, _) = analyze(&path, &["--set", "cable.model=\"rigid\"", "--strict"]);
    strict.code(0);
}

/// The mark silences the disagreement it names, not another one: a row whose stress
/// amplitude is also wrong is still reported, and only that row.
#[test]
fn known_inconsistent_column_silences_only_that_column() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| {
        t.replace("stress_amplitude = 53.474e6", "stress_amplitude = 63.474e6")
            .replace(
                "frequency = 1.0\n[[cable.dma]]",
                "frequency = 1.0\ndma_known_inconsistent = \"phase\"\n[[cable.dma]]",
            )
    });
    let (out, _) = analyze_ok(&path, &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    assert!(warnings[0].contains("row 3 (2 Hz)"), "{}", warnings[0]);
    assert!(!warnings[0].contains("row 1"), "{}", warnings[0]);
    let (strict, _) = analyze(&path, &["--strict"]);
    strict.code(2).stderr_has(&["1 problem", "cable.dma[2]"]);
}

/// `--strict` blames the column the warning names, in the warning's words.
#[test]
fn strict_and_warning_give_one_diagnosis() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, csv) = analyze(&path, &["--strict"]);
    out.code(2);
    assert!(csv.is_none(), "no output under --strict");
    let diagnosis = "the phase column agrees with neither storage_modulus nor loss_factor, which agree with each other";
    out.stderr_has(&["4 problems", diagnosis]);
    for row in 0..4 {
        out.stderr_has(&[&format!("`cable.dma[{row}].phase`")]);
    }
    assert!(
        !out.stderr.contains("].storage_modulus`") && !out.stderr.contains("].loss_factor`"),
        "{}",
        out.stderr
    );
    let (warned, _) = analyze_ok(&path, &[]);
    assert!(warned.stderr.contains(diagnosis), "{}", warned.stderr);
    // The marked file passes --strict.
    let (marked, _) = analyze(&config("paper.toml"), &["--strict"]);
    marked.code(0);
}

#[test]
fn known_inconsistent_must_name_a_column() {
    let (out, _) = analyze(
        &config("paper.toml"),
        &["--set", "cable.dma_known_inconsistent=\"phas\""],
    );
    out.code(2)
        .stderr_has(&["cable.dma_known_inconsistent", "\"phas\"", "loss_factor"]);
    // Without a table the mark is ignored with a warning, as `cable.frequency` is.
    let (out, _) = analyze_ok(
        &fixture("small.toml"),
        &["--set", "cable.dma_known_inconsistent=\"phase\""],
    );
    out.stderr_has(&["warning: cable.dma_known_inconsistent", "ignored"]);
}

/// A 4-cable robot whose anchors are apart is a rigid body that 4 cables cannot hold
/// against every wrench: the run is its equilibrium map (docs/model.md 11), and the message
/// says so. SCAMPI hangs stably everywhere on its grid.
#[test]
fn rigid_body_with_four_cables_gets_the_equilibrium_map() {
    let (out, csv) = analyze_ok(&config("scampi.toml"), &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    for needle in [
        "4 cables",
        "under-actuated",
        "equilibrium map",
        "x, y, z and the yaw",
        "roll, pitch",
    ] {
        assert!(
            warnings[0].contains(needle),
            "{needle:?} not in {}",
            warnings[0]
        );
    }
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 352);
    assert_eq!(map.cables(), 4);
    for col in [
        "roll",
        "pitch",
        "yaw",
        "l1",
        "l4",
        "stable",
        "stiffness_min",
    ] {
        map.col(col);
    }
    for r in 0..map.rows.len() {
        assert_eq!(map.get(r, "status"), "feasible", "row {r}");
        assert_eq!(map.get(r, "stable"), "true", "row {r}");
        // The yaw is commanded (platform.orientation), roll and pitch settle.
        assert_eq!(map.num(r, "yaw"), 0.0);
        assert!(map.num(r, "residual") < 1e-8 * 43.164, "row {r}");
    }
}

/// A crane whose cables share one anchor is a point mass: its translational workspace
/// is meaningful, and it is not told that few points will be feasible.
#[test]
fn point_mass_crane_is_not_warned_generically() {
    let (out, csv) = analyze_ok(&fixture("crane-point-mass.toml"), &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    assert!(
        warnings[0].contains("point mass") && warnings[0].contains("translational workspace"),
        "{}",
        warnings[0]
    );
    assert!(!out.stderr.contains("few or no"), "{}", out.stderr);
    assert!(!out.stderr.contains("at least 7"), "{}", out.stderr);
    let map = VoxelMap::parse(&csv);
    let feasible = (0..map.rows.len())
        .filter(|&r| map.get(r, "status") == "feasible")
        .count();
    assert!(
        feasible > map.rows.len() / 2,
        "{feasible} of {}",
        map.rows.len()
    );
    // With the centre of mass away from the common anchor the weight has a moment: a
    // pendulum, a rigid body, analysed for its equilibrium; it hangs plumb, the centre
    // of mass straight below the common anchor (roll and pitch 0 for a centre of mass
    // on the platform's z axis).
    let (out, csv) = analyze_ok(
        &fixture("crane-point-mass.toml"),
        &["--set", "platform.com=[0.0,0.0,-0.1]"],
    );
    out.stderr_has(&["under-actuated", "equilibrium map"]);
    let map = VoxelMap::parse(&csv);
    for r in 0..map.rows.len() {
        assert!(map.num(r, "roll").abs() < 1e-9 && map.num(r, "pitch").abs() < 1e-9);
    }
}

/// The 3-cable point-mass crane: the tensions are the 3 x 3 solve of the force balance
/// `sum t_i u_i = -m g`, here by Cramer's rule from the config's numbers.
#[test]
fn three_cable_crane_tensions_are_the_three_by_three_solve() {
    let (out, csv) = analyze_ok(&fixture("crane-3-point-mass.toml"), &[]);
    out.stderr_has(&["3 cables holding a point mass", "equilibrium map"]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 352);
    assert_eq!(map.cables(), 3);
    let pulleys = [
        [-1.98747, -8.31966, 8.47185],
        [2.51934, -8.38850, 8.46902],
        [0.46, 4.80, 8.367],
    ];
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let mut feasible = 0;
    for r in 0..map.rows.len() {
        let p = [map.num(r, "x"), map.num(r, "y"), map.num(r, "z")];
        // Columns: unit vectors from the mass to each pulley; right side m g up.
        let mut cols = [[0.0; 3]; 3];
        for (i, q) in pulleys.iter().enumerate() {
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            cols[i] = [d[0] / n, d[1] / n, d[2] / n];
            assert!((map.num(r, &format!("l{}", i + 1)) - n).abs() < 1e-9);
        }
        let rhs = [0.0, 0.0, 4.4 * 9.81];
        let a = |c: [[f64; 3]; 3]| {
            [
                [c[0][0], c[1][0], c[2][0]],
                [c[0][1], c[1][1], c[2][1]],
                [c[0][2], c[1][2], c[2][2]],
            ]
        };
        let d0 = det(a(cols));
        let mut t = [0.0; 3];
        for (i, ti) in t.iter_mut().enumerate() {
            let mut c = cols;
            c[i] = rhs;
            *ti = det(a(c)) / d0;
            let got = map.num(r, &format!("t{}", i + 1));
            assert!(
                (got - *ti).abs() < 1e-9 * ti.abs().max(1.0),
                "row {r} t{}: {got} vs {ti}",
                i + 1
            );
        }
        let inside = t.iter().all(|&x| x >= 0.0);
        assert_eq!(map.get(r, "status") == "feasible", inside, "row {r}");
        feasible += usize::from(inside);
    }
    assert!(feasible > 0 && feasible < map.rows.len(), "{feasible}");
}

/// The README's own-robot config is `configs/minimal.toml`, and analyze runs it.
#[test]
fn minimal_config_runs_and_is_the_one_in_the_readme() {
    let (out, csv) = analyze_ok(&config("minimal.toml"), &[]);
    assert!(warning_lines(&out.stderr).is_empty(), "{}", out.stderr);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 343);
    assert_eq!(map.cables(), 8);
    let feasible = (0..343)
        .filter(|&r| map.get(r, "status") == "feasible")
        .count();
    assert!(feasible > 0, "the minimal robot has a workspace");
    let text = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let readme = std::fs::read_to_string(super::common::root().join("README.md")).unwrap();
    assert!(
        readme.contains(&text),
        "README.md shows configs/minimal.toml verbatim"
    );
}

/// The stiffness eigenvalue mixes translations and rotations: the summary says so.
#[test]
fn summary_names_the_units_of_the_stiffness_eigenvalue() {
    let line = paper_run().stderr.lines().last().unwrap_or_default();
    assert!(
        line.contains(
            "smallest stiffness eigenvalue 2.6572e3 (mixed units: N/m for translations, N m/rad for rotations)"
        ),
        "{line}"
    );
}

/// A refined run's share of feasible points is not a share of the workspace: the
/// summary says "of the evaluated points" and gives the volume, which lies between the
/// feasible cells' and the whole box's.
#[test]
fn refine_summary_gives_the_volume_not_a_workspace_fraction() {
    let (out, _) = analyze_ok(
        &config("paper.toml"),
        &[
            "--refine",
            "2",
            "--accel",
            "100,0,0",
            "--set",
            "cable.model=\"rigid\"",
        ],
    );
    let line = out.stderr.lines().last().unwrap_or_default();
    assert!(line.contains("% of the evaluated points)"), "{line}");
    let volume: f64 = line
        .split("workspace volume ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no workspace volume in {line}"));
    assert!(line.contains(" m^3 "), "{line}");
    // The box is 0.6 x 0.6 x 0.6 m; 5 of 343 points are infeasible, all at the box's
    // edge, so the volume is a little below the box's.
    assert!(volume < 0.216 && volume > 0.9 * 0.216, "{volume}");
}
