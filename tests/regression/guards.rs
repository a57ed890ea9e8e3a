//! Answers given where the run should have refused, or said what it left out: keys the
//! equilibrium map ignored, work without an estimate, scales and patterns the margin
//! cannot use, reports that name the wrong thing.

use crate::cli::common::{analyze, analyze_ok, cdpr, cdpr_in, config, fixture, tempdir, VoxelMap};
use std::path::{Path, PathBuf};

#[path = "../../examples/scampi_to_csv.rs"]
mod scampi_to_csv;

/// `configs/scampi.toml` with `extra` appended, written into `dir`.
fn scampi_with(dir: &Path, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(config("scampi.toml")).unwrap();
    let path = dir.join("scampi-edited.toml");
    std::fs::write(&path, format!("{text}\n{extra}\n")).unwrap();
    path
}

/// The equilibrium map (4 cables) ignored `[[obstacles]]`: with a box enclosing the whole
/// robot every position was written `feasible`.
#[test]
fn equilibrium_map_checks_obstacles_at_the_equilibrium_pose() {
    let dir = tempdir();
    let (_, free) = analyze_ok(&config("scampi.toml"), &[]);
    let free = VoxelMap::parse(&free);
    assert!(
        free.feasible_count() > 0,
        "the free robot has an equilibrium workspace"
    );
    let boxed = scampi_with(
        dir.path(),
        "[[obstacles]]\nname = \"hall\"\ncentre = [0.0, -2.0, 4.0]\nsize = [30.0, 30.0, 30.0]\n",
    );
    let (out, csv) = analyze_ok(&boxed, &[]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(
        map.feasible_count(),
        0,
        "an obstacle around everything leaves no workspace"
    );
    let status = map.col("status");
    let interfering = map
        .rows
        .iter()
        .filter(|r| r[status] == "interference")
        .count();
    // Every position that was feasible now interferes (and so may others).
    assert!(interfering >= free.feasible_count(), "{out:?}");
    let summary = format!("{interfering} interference ({interfering} obstacle)");
    out.stderr_has(&[summary.as_str()]);
}

/// A cable-cable clearance is honoured too: with a clearance larger than the frame every
/// equilibrium interferes, and with the default none does.
#[test]
fn equilibrium_map_checks_cable_clearance() {
    let dir = tempdir();
    let wide = scampi_with(
        dir.path(),
        "[interference]\ncable_cable = true\nclearance = 20.0\n",
    );
    let (_, csv) = analyze_ok(&wide, &[]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.feasible_count(), 0);
    let cause = map.col("status");
    assert!(map.rows.iter().any(|r| r[cause] == "interference"));
}

/// 100 cables made the margin enumerate C(100, 5) = 7.5e7 facet candidates per point
/// (12 s each) without a word; it is refused before any work, with the estimate.
#[test]
fn margin_of_a_hundred_cables_is_refused_with_its_cost() {
    let dir = tempdir();
    let mut text = String::from(
        "gravity = [0.0, 0.0, -9.81]\n[platform]\nmass = 1.0\ninertia = [0.01, 0.01, 0.01]\n\
         [cable]\ndiameter = 0.002\ntension_min = 0.0\ntension_max = 1000.0\n\
         [grid]\nx = [0.0, 0.0]\ny = [0.0, 0.0]\nz = [0.5, 0.5]\nstep = 0.1\n",
    );
    for i in 0..100 {
        let a = i as f64 * std::f64::consts::TAU / 100.0;
        let z = if i % 2 == 0 { 1.0 } else { 0.0 };
        text.push_str(&format!(
            "[[cables]]\nname = \"c{i}\"\npulley = [{:.6}, {:.6}, {z}]\nanchor = [{:.6}, {:.6}, {:.3}]\n",
            a.cos(),
            a.sin(),
            0.05 * a.cos(),
            0.05 * a.sin(),
            z * 0.1 - 0.05
        ));
    }
    let path = dir.path().join("hundred.toml");
    std::fs::write(&path, text).unwrap();
    let (out, csv) = analyze(&path, &["--columns", "margin"]);
    out.code(2)
        .stderr_has(&["--columns", "margin", "C(100, 5)", "per point"]);
    assert!(csv.is_none());
    // Without the margin the same robot is analysed.
    analyze_ok(&path, &[]);
}

/// `moment_scale` of 1e12 m or 1e-300 m gave empty margins with a false
/// "rank-deficient".
#[test]
fn absurd_moment_scales_are_refused() {
    for scale in ["1e12", "1e-300"] {
        let set = format!("metrics.moment_scale={scale}");
        let (out, csv) = analyze(
            &config("paper.toml"),
            &["--set", &set, "--columns", "margin"],
        );
        out.code(2)
            .stderr_has(&["metrics.moment_scale", "1e-6 to 1e6 m"]);
        assert!(csv.is_none());
    }
    // The ends of the range give full margins.
    for scale in ["1e-6", "1e6"] {
        let set = format!("metrics.moment_scale={scale}");
        let (_, csv) = analyze_ok(
            &fixture("small.toml"),
            &["--set", &set, "--columns", "margin"],
        );
        let map = VoxelMap::parse(&csv);
        let margin = map.col("margin");
        assert!(
            map.rows.iter().all(|r| !r[margin].is_empty()),
            "scale {scale}"
        );
    }
}

/// Under 2T the y force is not balanced: gravity along y was answered with zero tensions.
#[test]
fn planar_pattern_with_gravity_out_of_plane_is_refused() {
    let (out, csv) = analyze(
        &fixture("planar4.toml"),
        &[
            "--set",
            "platform.motion=\"2T\"",
            "--set",
            "gravity=[0.0,-9.81,0.0]",
        ],
    );
    out.code(2).stderr_has(&["gravity", "x-z plane", "2T"]);
    assert!(csv.is_none());
}

/// One point reported "workspace volume 1.000000 m^0"; a flat grid called m^2 a volume.
#[test]
fn summary_names_the_extent_by_its_dimensions() {
    let (point, _) = analyze_ok(
        &config("paper.toml"),
        &[
            "--set",
            "grid.x=[0.0,0.0]",
            "--set",
            "grid.y=[0.0,0.0]",
            "--set",
            "grid.z=[0.3,0.3]",
        ],
    );
    assert!(!point.stderr.contains("m^0"), "{}", point.stderr);
    assert!(!point.stderr.contains("volume"), "{}", point.stderr);
    point.stderr_has(&["1 point,"]);
    let (flat, _) = analyze_ok(&config("paper.toml"), &["--set", "grid.z=[0.3,0.3]"]);
    flat.stderr_has(&["workspace area", "m^2"]);
    assert!(!flat.stderr.contains("volume"), "{}", flat.stderr);
}

/// The VTK export dropped the `wrench_closure` column.
#[test]
fn vtk_export_carries_wrench_closure() {
    let dir = tempdir();
    let map = dir.path().join("closure.csv");
    let out = cdpr([
        "analyze",
        fixture("small.toml").to_str().unwrap(),
        "-o",
        map.to_str().unwrap(),
        "--set",
        "analysis.condition=\"wrench_closure\"",
    ]);
    out.code(0);
    let header = std::fs::read_to_string(&map).unwrap();
    assert!(header.contains("wrench_closure"), "the map has the column");
    let vti = dir.path().join("closure.vti");
    cdpr([
        "export",
        "--vtk",
        vti.to_str().unwrap(),
        map.to_str().unwrap(),
    ])
    .code(0);
    let vtk = std::fs::read_to_string(&vti).unwrap();
    assert!(
        vtk.contains("Name=\"wrench_closure\""),
        "{}",
        &vtk[..vtk.len().min(2000)]
    );
}

/// `analyze --plot` drew from the CSV's staged file and its legends read `voxel map
/// .cdpr-wfw-XXXX.tmp`: its pictures are now the same bytes as `plot` draws from the
/// final file.
#[test]
fn plot_legends_name_the_final_voxel_map() {
    let dir = tempdir();
    let cfg = fixture("small.toml");
    cdpr_in(
        dir.path(),
        [
            "analyze",
            cfg.to_str().unwrap(),
            "-o",
            "m.csv",
            "--plot",
            "pictures",
        ],
    )
    .code(0);
    cdpr_in(
        dir.path(),
        [
            "plot",
            "m.csv",
            "-o",
            "front.png",
            "--view",
            "front-x",
            "--frame",
            cfg.to_str().unwrap(),
        ],
    )
    .code(0);
    let drawn = std::fs::read(dir.path().join("pictures/m-front-x.png")).unwrap();
    let again = std::fs::read(dir.path().join("front.png")).unwrap();
    assert!(
        drawn == again,
        "analyze --plot and plot draw different legends"
    );
}

/// The SCAMPI converter printed "not found ... nothing converted" and exited 0.
#[test]
fn scampi_converter_fails_without_its_data() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    let args = vec![
        "scampi_to_csv".to_string(),
        out.display().to_string(),
        dir.path().join("no-such-folder").display().to_string(),
    ];
    assert_eq!(scampi_to_csv::run(&args), 2);
    assert!(!out.exists(), "nothing is written");
    assert_eq!(scampi_to_csv::run(&args[..1]), 2, "no arguments");
}
