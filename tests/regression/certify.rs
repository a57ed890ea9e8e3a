//! `analyze --certify`: the box map's file, its summary and its agreement with the
//! point analysis through the command line, and the options it refuses.

use crate::cli::common::{analyze, cdpr, config, tempdir};

/// One row of a box map: the box, its status and its cause.
struct Row {
    lo: [f64; 3],
    hi: [f64; 3],
    status: String,
    cause: String,
}

fn parse_boxes(text: &str) -> Vec<Row> {
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("xmin,xmax,ymin,ymax,zmin,zmax,status,depth,cause,excess")
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 10, "{l}");
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            Row {
                lo: [n(0), n(2), n(4)],
                hi: [n(1), n(3), n(5)],
                status: f[6].to_string(),
                cause: f[8].to_string(),
            }
        })
        .collect()
}

fn volume(r: &Row) -> f64 {
    (0..3).map(|a| r.hi[a] - r.lo[a]).product()
}

/// The paper's robot with `tension_max = 1000` and one load case of 100 m/s^2 along x:
/// the box map tiles the grid's extent, its summary's volumes are those of its rows,
/// and every point of a 5 cm grid inside an `in` box is feasible and inside an `out`
/// box infeasible by the point analysis (a second run of the tool).
#[test]
fn certify_box_map_tiles_the_extent_and_agrees_with_the_grid() {
    let dir = tempdir();
    let paper = config("paper-box.toml");
    let boxes = dir.path().join("boxes.csv");
    let summary = dir.path().join("boxes.json");
    let common = ["--set", "cable.tension_max=1000", "--accel", "100,0,0"];
    let mut args: Vec<&str> = vec!["analyze", paper.to_str().unwrap()];
    args.extend(common);
    args.extend([
        "--certify",
        "15",
        "-o",
        boxes.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    let out = cdpr(&args);
    out.code(0).stderr_has(&[
        "certified inner volume",
        "outer bound",
        "undecided",
        "grid estimate",
    ]);
    let rows = parse_boxes(&std::fs::read_to_string(&boxes).unwrap());
    let total: f64 = rows.iter().map(volume).sum();
    let extent = 0.6f64.powi(3);
    assert!((total - extent).abs() < 1e-9, "{total}");
    let of = |s: &str| -> f64 { rows.iter().filter(|r| r.status == s).map(volume).sum() };
    let (inner, out_v, undecided) = (of("in"), of("out"), of("undecided"));
    assert!((inner + out_v + undecided - total).abs() < 1e-9);
    assert!(inner > 0.2 * extent, "{inner}");
    for r in &rows {
        assert!(["in", "out", "undecided"].contains(&r.status.as_str()));
        assert_eq!(r.status == "out", !r.cause.is_empty(), "{}", r.cause);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let v = &json["volumes"];
    assert!((v["inner"].as_f64().unwrap() - inner).abs() < 1e-9);
    assert!((v["outer"].as_f64().unwrap() - (inner + undecided)).abs() < 1e-9);
    assert!((v["undecided_share"].as_f64().unwrap() - undecided / total).abs() < 1e-9);

    // The point analysis on a 5 cm grid, in a separate run.
    let mut extra: Vec<&str> = common.to_vec();
    extra.extend(["--set", "grid.step=0.05"]);
    let (out, csv) = analyze(&paper, &extra);
    out.code(0);
    let csv = csv.unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let status = header.iter().position(|h| *h == "status").unwrap();
    let (mut in_checked, mut feasible_in_in) = (0, 0);
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let p: [f64; 3] = [0, 1, 2].map(|a| f[a].parse().unwrap());
        let feasible = f[status] == "feasible";
        for r in rows
            .iter()
            .filter(|r| (0..3).all(|a| r.lo[a] <= p[a] && p[a] <= r.hi[a]))
        {
            match r.status.as_str() {
                "in" => {
                    in_checked += 1;
                    feasible_in_in += usize::from(feasible);
                    assert!(feasible, "{p:?} in an `in` box is {}", f[status]);
                }
                "out" => assert!(!feasible, "{p:?} in an `out` box is feasible"),
                _ => {}
            }
        }
    }
    assert!(in_checked > 100, "{in_checked} grid points in `in` boxes");
    assert_eq!(in_checked, feasible_in_in);
}

/// `--certify` with `--shard` is refused (a box map is not sharded), naming both, and
/// writes nothing.
#[test]
fn certify_with_shard_is_refused() {
    let (out, csv) = analyze(
        &config("paper-box.toml"),
        &["--certify", "6", "--shard", "1/2"],
    );
    out.code(2)
        .stderr_has(&["--certify", "--shard", "not supported"]);
    assert!(csv.is_none());
}

/// A config the proof does not cover, and a depth beyond the limit, are refused with
/// what is wrong and what is expected.
#[test]
fn certify_of_what_the_proof_does_not_cover_is_refused() {
    let paper = config("paper-box.toml");
    let (out, csv) = analyze(
        &paper,
        &[
            "--certify",
            "6",
            "--set",
            "cable.model=\"catenary\"",
            "--set",
            "cable.weight_per_length=0.1",
        ],
    );
    out.code(2).stderr_has(&["certify", "catenary"]);
    assert!(csv.is_none());
    let (out, csv) = analyze(&paper, &["--certify", "31"]);
    out.code(2).stderr_has(&["certify", "0..=30"]);
    assert!(csv.is_none());
}

/// The paper's robot of the test above, its box map at depth 15 and its default grid
/// (10 cm), written once for the tests of `plot` and `compare` on box maps.
fn box_and_grid() -> &'static (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    static RUN: std::sync::OnceLock<(tempfile::TempDir, std::path::PathBuf, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempdir();
        let paper = config("paper-box.toml");
        let boxes = dir.path().join("boxes.csv");
        let grid = dir.path().join("grid.csv");
        let common = ["--set", "cable.tension_max=1000", "--accel", "100,0,0"];
        let mut args: Vec<&str> = vec!["analyze", paper.to_str().unwrap()];
        args.extend(common);
        let mut with_boxes = args.clone();
        with_boxes.extend(["--certify", "15", "-o", boxes.to_str().unwrap()]);
        cdpr(&with_boxes).code(0);
        args.extend(["-o", grid.to_str().unwrap()]);
        cdpr(&args).code(0);
        (dir, boxes, grid)
    })
}

/// `plot` of a box map draws a slice of the requested size; the options of voxel-map
/// pictures (a 3D view, a colouring, an SVG) and a missing `--slice` are refused.
#[test]
fn plot_of_a_box_map_draws_a_slice_and_refuses_what_does_not_apply() {
    let (dir, boxes, _) = box_and_grid();
    let png = dir.path().join("boxes-z.png");
    let b = boxes.to_str().unwrap();
    let p = png.to_str().unwrap();
    cdpr(["plot", b, "-o", p, "--slice", "z=0.4", "--size", "640x480"])
        .code(0)
        .stderr_has(&["boxes the plane crosses"]);
    let bytes = std::fs::read(&png).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes[..]));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (640, 480));
    for extra in [
        &["--view", "iso"][..],
        &["--slice", "z=0.4", "--color", "feasible"],
        &["--slice", "z=0.4", "--range", "0,1"],
        &[],
    ] {
        let mut args = vec!["plot", b, "-o", p];
        args.extend(extra);
        cdpr(&args).code(2).stderr_has(&["box map"]);
    }
    let svg = dir.path().join("boxes.svg");
    cdpr(["plot", b, "-o", svg.to_str().unwrap(), "--slice", "z=0.4"])
        .code(2)
        .stderr_has(&["PNG"]);
    cdpr(["plot", b, "-o", p, "--slice", "z=2"])
        .code(2)
        .stderr_has(&["slice", "spans"]);
}

/// `compare BOXES GRID`: the honest pair passes and counts the feasible points in
/// `undecided` boxes; a box map doctored so that its `in` boxes read `out` puts the
/// feasible points they hold into `out` boxes, and fails with exit 1 naming them.
#[test]
fn compare_of_a_box_map_and_a_grid_finds_feasible_points_in_out_boxes() {
    let (dir, boxes, grid) = box_and_grid();
    let (b, g) = (boxes.to_str().unwrap(), grid.to_str().unwrap());
    let honest = cdpr(["compare", b, g]);
    honest.code(0).stdout_has(&[
        "feasible points in out boxes: 0",
        "infeasible points in in boxes: 0",
        "PASS",
    ]);
    let count = |text: &str, key: &str| -> usize {
        let line = text.lines().find(|l| l.starts_with(key)).unwrap();
        line[key.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let points = count(&honest.stdout, "");
    let undecided_total: usize = honest
        .stdout
        .lines()
        .find(|l| l.starts_with("feasible points in undecided boxes: "))
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let text = std::fs::read_to_string(boxes).unwrap();
    let ins = text.lines().filter(|l| l.contains(",in,")).count();
    assert!(ins > 0 && points == 343, "{ins} in boxes, {points} points");
    // Every grid point outside undecided boxes is in an `in` box here (there are no
    // `out` boxes at this load), and so feasible.
    assert!(!text.contains(",out,"));
    let in_in_boxes = points - undecided_total;
    assert!(in_in_boxes > 0);
    let doctored = dir.path().join("doctored.csv");
    std::fs::write(&doctored, text.replace(",in,", ",out,")).unwrap();
    let out = cdpr(["compare", doctored.to_str().unwrap(), g]);
    out.code(1).stdout_has(&["FAIL", "feasible in an out box"]);
    assert_eq!(
        count(&out.stdout, "feasible points in out boxes: "),
        in_in_boxes
    );
    // Two box maps are not a comparison of a box map and a grid.
    cdpr(["compare", b, doctored.to_str().unwrap()])
        .code(2)
        .stderr_has(&["box map"]);
}
