//! No input makes the tool panic: odd configs are refused with exit code 2.

use super::common::{analyze, cdpr, fixture, tempdir};

#[test]
fn odd_configs_are_refused_without_panic() {
    for name in [
        "empty.toml",
        "mass-string.toml",
        "short-array.toml",
        "negative-radius.toml",
        "negative-accel-box.toml",
    ] {
        let (out, csv) = analyze(&fixture(name), &[]);
        out.code(2).stderr_has(&[name]);
        assert!(csv.is_none(), "{name}: an output file was written");
    }
}

#[test]
fn garbage_files_are_refused_without_panic() {
    let dir = tempdir();
    let inputs: [(&str, &[u8]); 4] = [
        (
            "binary.toml",
            &[0x00, 0xff, 0xfe, 0x80, 0x01, b'\n', 0xc3, 0x28, 0x00],
        ),
        ("text.toml", b"[[[ = = ]\n\"unterminated\nx = \n"),
        ("nul.toml", b"name = \"a\0b\"\n"),
        ("array-of-platforms.toml", b"[[platform]]\nmass = 1.0\n"),
    ];
    for (name, bytes) in inputs {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = cdpr(["analyze", path.to_str().unwrap(), "-o", "-"]);
        out.code(2).stderr_has(&[name]);
        assert_eq!(out.stdout, "", "{name}: nothing on standard output");
    }
}

#[test]
fn negative_radius_names_the_key() {
    let (out, _) = analyze(&fixture("negative-radius.toml"), &[]);
    out.code(2)
        .stderr_has(&["negative-radius.toml:16", "`pulley.radius`", ">= 0"]);
}

#[test]
fn negative_accel_box_names_the_key() {
    let (out, _) = analyze(&fixture("negative-accel-box.toml"), &[]);
    out.code(2).stderr_has(&[
        "negative-accel-box.toml:62",
        "`load_cases[0].accel_box`",
        ">= 0",
    ]);
}

/// 1e308 is a finite float, but the wrench it implies is not: the config is unusable.
#[test]
fn huge_mass_is_refused() {
    let (out, _) = analyze(&fixture("huge-mass.toml"), &[]);
    out.code(2).stderr_has(&["huge-mass.toml"]);
}

/// Coordinates of 1e308 m overflow when the grid is built: refuse the grid, do not crash.
#[test]
fn huge_grid_coordinates_are_refused_without_panic() {
    let (out, _) = analyze(&fixture("huge-grid.toml"), &[]);
    out.code(2).stderr_has(&["huge-grid.toml", "grid"]);
}
