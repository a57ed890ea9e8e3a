//! The two stages of the command line: the binary parses the flags into the library's
//! types, and the library's messages name options that the binary writes as flags.

use super::common::{cdpr, config, tempdir};

/// `--solver` sets the method as a typed value; the run is the one of
/// `--set solver.method=...`, down to the run hash of a shard's sidecar.
#[test]
fn solver_flag_and_solver_override_are_the_same_run() {
    let dir = tempdir();
    let c = config("minimal.toml").display().to_string();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(format!("{name}.csv"));
        let mut args = vec![
            "analyze",
            &c,
            "--quiet",
            "--shard",
            "1/1",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        cdpr(args).code(0);
        let csv = std::fs::read_to_string(&out).unwrap();
        let meta = std::fs::read_to_string(dir.path().join(format!("{name}.csv.meta.json")))
            .expect("a sidecar");
        (csv, meta)
    };
    for method in ["nullspace", "clarabel"] {
        let flag = run(&format!("flag-{method}"), &["--solver", method]);
        let set = format!("solver.method=\"{method}\"");
        let over = run(&format!("set-{method}"), &["--set", &set]);
        assert_eq!(flag, over, "{method}");
    }
    let out = cdpr(["pose", &c, "--at", "0,0,0.5", "--solver", "simplex"]);
    out.code(2)
        .stderr_has(&["simplex", "clarabel", "nullspace", "auto"]);
}

/// Options the library refuses by name come out as the flags the user typed.
#[test]
fn library_option_errors_print_as_flags() {
    let c = config("minimal.toml").display().to_string();
    cdpr(["analyze", &c, "-o", "-", "--threads", "0"])
        .code(2)
        .stderr_has(&["error: --threads 0: must be at least 1"]);
    cdpr(["analyze", &c, "-o", "-", "--refine", "99"])
        .code(2)
        .stderr_has(&["error: --refine 99: must be in 1..="]);
    cdpr(["sweep", &c, "--accel-along", "0,0,0", "--magnitudes", "1"])
        .code(2)
        .stderr_has(&["error: --accel-along [0.0, 0.0, 0.0]: the direction must be non-zero"]);
}
