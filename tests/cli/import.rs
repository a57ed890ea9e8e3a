//! `import caspr`: CASPR model files written as configs that `analyze` accepts; the
//! published models (where `../shared/data/geometry/caspr` is at hand) give the voxel
//! maps of the hand-made configs of the same robots.

use super::common::*;
use std::path::{Path, PathBuf};

/// Where the published CASPR models lie, relative to the repository root.
const CASPR_DIR: &str = "../shared/data/geometry/caspr";

/// The bodies and cables files of the published model `name`, or `None` (said on
/// standard error) where the folder is absent.
fn published(name: &str) -> Option<(PathBuf, PathBuf)> {
    let dir = root().join(CASPR_DIR).join(name);
    let find = |suffix: &str| {
        std::fs::read_dir(&dir).ok()?.find_map(|e| {
            let p = e.ok()?.path();
            p.to_string_lossy().ends_with(suffix).then_some(p)
        })
    };
    match (find("_bodies.xml"), find("_cables.xml")) {
        (Some(b), Some(c)) => Some((b, c)),
        _ => {
            eprintln!(
                "skipped: {CASPR_DIR}/{name} is absent, so the published CASPR model cannot be imported here"
            );
            None
        }
    }
}

/// Imports `bodies` and `cables` (with `extra` arguments) into `dir/robot.toml`.
fn import(dir: &Path, bodies: &Path, cables: &Path, extra: &[&str]) -> (Outcome, PathBuf) {
    let out = dir.join("robot.toml");
    let mut args = vec![
        "import".into(),
        "caspr".into(),
        bodies.to_string_lossy().into_owned(),
        cables.to_string_lossy().into_owned(),
        "-o".into(),
        out.to_string_lossy().into_owned(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    (cdpr(&args), out)
}

fn cube() -> (PathBuf, PathBuf) {
    (
        fixture("caspr/cube_bodies.xml"),
        fixture("caspr/cube_cables.xml"),
    )
}

#[test]
fn import_caspr_writes_a_config_that_analyze_accepts_and_says_what_it_left_out() {
    let dir = tempdir();
    let (b, c) = cube();
    let (outcome, out) = import(dir.path(), &b, &c, &[]);
    outcome.code(0).stderr_has(&[
        "note: not carried over: ",
        "cube_bodies.xml:8: the joint's rotation range",
        "cube_cables.xml:7: the other cable sets of the file (from_com)",
        "imported 8 cables of cable set `twisted`",
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("# Not carried over:"), "{text}");
    // The inertia of the file is about the joint: 0.14 - 4 * 0.1^2 about the centre of
    // mass, 0.1 m above it.
    assert!(
        text.contains("inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.2]]"),
        "{text}"
    );
    let (outcome, csv) = analyze_ok(&out, &["--quiet"]);
    outcome.code(0);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 21 * 21 * 21);
    assert!(map.rows.iter().any(|r| r[map.col("feasible")] == "true"));
}

/// The second set of the fixture is the first with its platform points measured from
/// the centre of mass: one robot, so one voxel map.
#[test]
fn import_caspr_platform_points_from_the_centre_of_mass_give_the_same_robot() {
    let dir = tempdir();
    let (b, c) = cube();
    let (outcome, joint) = import(dir.path(), &b, &c, &[]);
    outcome.code(0);
    let joint_map = analyze_ok(&joint, &["--quiet"]).1;
    let (outcome, com) = import(dir.path(), &b, &c, &["--cable-set", "from_com"]);
    outcome.code(0).stderr_has(&["cable set `from_com`"]);
    assert_eq!(analyze_ok(&com, &["--quiet"]).1, joint_map);
}

#[test]
fn import_caspr_refuses_what_it_cannot_read_with_file_and_line_and_writes_nothing() {
    let dir = tempdir();
    let (b, c) = cube();
    let text = std::fs::read_to_string(&c).unwrap();
    let broken = dir.path().join("broken_cables.xml");
    std::fs::write(
        &broken,
        text.replacen(
            "<force_max>400.0</force_max>",
            "<force_max>x</force_max>",
            1,
        ),
    )
    .unwrap();
    let (outcome, out) = import(dir.path(), &b, &broken, &[]);
    outcome.code(2).stderr_has(&[
        &format!(
            "error: {}:12: <force_max>: cannot read \"x\"",
            broken.display()
        ),
        "expected numbers",
    ]);
    assert!(!out.exists());
    let (outcome, _) = import(dir.path(), &b, &c, &["--cable-set", "heavy"]);
    outcome
        .code(2)
        .stderr_has(&["error: --cable-set heavy: ", "`twisted`, `from_com`"]);
    let (outcome, _) = import(dir.path(), &c, &b, &[]);
    outcome
        .code(2)
        .stderr_has(&["cube_cables.xml:7: the root element is <cables>"]);
}

#[test]
fn import_caspr_without_output_prints_the_config() {
    let (b, c) = cube();
    let outcome = cdpr([
        "import".as_ref(),
        "caspr".as_ref(),
        b.as_os_str(),
        c.as_os_str(),
    ]);
    outcome
        .code(0)
        .stdout_has(&["name = \"twisted cube\"", "[[cables]]", "[grid]"])
        .stderr_has(&["into standard output"]);
}

/// Replaces the imported config's grid and load cases (the import's choices) by those
/// of the hand-made config: what is left came from the model files.
fn with_grid_and_load_cases_of(imported: &Path, hand: &Path) -> String {
    let read =
        |p: &Path| -> toml::Table { toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let (mut t, h) = (read(imported), read(hand));
    for key in ["grid", "load_cases"] {
        t.insert(key.into(), h[key].clone());
    }
    toml::to_string(&t).unwrap()
}

/// The published IPAnema 1 and CoGiRo models give byte for byte the voxel maps of
/// `configs/ipanema1.toml` and `configs/cogiro.toml` (typed in from the same files),
/// on those configs' grids and load cases.
#[test]
fn import_caspr_of_ipanema1_and_cogiro_gives_the_voxel_maps_of_the_hand_made_configs() {
    for (model, hand) in [("IPAnema_1", "ipanema1.toml"), ("CoGiRo", "cogiro.toml")] {
        let Some((b, c)) = published(model) else {
            continue;
        };
        let dir = tempdir();
        let (outcome, out) = import(dir.path(), &b, &c, &[]);
        outcome.code(0);
        let same = dir.path().join("same.toml");
        std::fs::write(&same, with_grid_and_load_cases_of(&out, &config(hand))).unwrap();
        let imported = analyze_ok(&same, &["--quiet"]).1;
        let expected = analyze_ok(&config(hand), &["--quiet"]).1;
        let map = VoxelMap::parse(&expected);
        let feasible = map
            .rows
            .iter()
            .filter(|r| r[map.col("feasible")] == "true")
            .count();
        assert!(
            feasible > 0 && feasible < map.rows.len(),
            "{model}: {feasible}"
        );
        assert!(imported == expected, "{model}: the voxel maps differ");
        // And the import's own grid analyses.
        analyze_ok(&out, &["--quiet"]);
    }
}

/// Every published model imports and analyses, but the NIST RoboCrane, whose cables
/// have different force limits: refused at its second cable.
#[test]
fn import_caspr_of_the_published_models_analyses_or_refuses_with_the_line() {
    for model in [
        "IPAnema_2",
        "KNTU_planar",
        "SEGESTA",
        "The_Cable_Robot_Simulator",
        "NIST_ROBOCRANE",
    ] {
        let Some((b, c)) = published(model) else {
            continue;
        };
        let dir = tempdir();
        let (outcome, out) = import(dir.path(), &b, &c, &[]);
        if model == "NIST_ROBOCRANE" {
            outcome.code(2).stderr_has(&[
                "NIST_RoboCrane_cables.xml:23: cable `cable 2` has force limits [0, 5000] N and cable `cable 1` (line 7) [0, 1000] N",
                "one tension interval",
            ]);
            continue;
        }
        outcome.code(0);
        let (_, csv) = analyze_ok(&out, &["--quiet"]);
        let map = VoxelMap::parse(&csv);
        let feasible = map
            .rows
            .iter()
            .filter(|r| r[map.col("feasible")] == "true")
            .count();
        assert!(feasible > 0, "{model}: no feasible point");
        if model == "KNTU_planar" {
            let text = std::fs::read_to_string(&out).unwrap();
            assert!(text.contains("motion = \"1R2T\""), "{text}");
        }
    }
}
