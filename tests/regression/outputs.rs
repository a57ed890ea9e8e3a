//! Files lost or half-written: inputs overwritten by outputs, write errors, signals.
//! One test per fixed bug, each named after the defect it guards against and failing on
//! the code before the fix. Grouped by what went wrong.

use crate::cli::common::{config, listing, tempdir};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a run here may take before it is killed and the test fails.
const TIMEOUT: Duration = Duration::from_secs(60);

/// What a run did.
#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Run {
    #[track_caller]
    fn code(&self, expected: i32) -> &Self {
        assert_eq!(self.code, Some(expected), "{self:#?}");
        assert!(!self.stderr.contains("panicked"), "{self:#?}");
        self
    }

    #[track_caller]
    fn says(&self, needles: &[&str]) -> &Self {
        for n in needles {
            assert!(self.stderr.contains(n), "stderr lacks {n:?}\n{self:#?}");
        }
        self
    }
}

fn bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("cdpr-wfw")
}

/// Runs `command` to its end, killing it after [`TIMEOUT`] (then the test fails).
fn finish(mut command: Command) -> Run {
    let dir = tempdir();
    let (out, err) = (dir.path().join("stdout"), dir.path().join("stderr"));
    let mut child = command
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("cannot start the command");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{command:?} still ran after {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Run {
        code: status.code(),
        stdout: std::fs::read_to_string(&out).unwrap_or_default(),
        stderr: std::fs::read_to_string(&err).unwrap_or_default(),
    }
}

/// Runs `cdpr-wfw ARGS` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Run {
    let mut c = Command::new(bin());
    c.current_dir(dir).args(args);
    finish(c)
}

/// Runs `sh -c SCRIPT` in `dir` with `$CDPR` the binary (for redirections the test
/// harness cannot make: `>&-`, `2>/dev/full`). Its own stdout and stderr go to files.
fn sh_in(dir: &Path, script: &str) -> Run {
    let mut c = Command::new("sh");
    c.current_dir(dir).env("CDPR", bin()).args(["-c", script]);
    finish(c)
}

/// A copy of the paper's config (343 points) in `dir`, as `name`.
fn small_config(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn has_dev_full() -> bool {
    if Path::new("/dev/full").exists() {
        true
    } else {
        eprintln!("skipped: this system has no /dev/full");
        false
    }
}

/// `analyze same.toml -o same.toml`, `compare A B --report A`, `merge p1 p2 p3 -o p1`,
/// `fit C M --report M`, `dma S --report S`: the input was replaced, exit 0.
#[test]
fn an_output_on_an_input_path_is_refused_and_the_input_kept() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "same.toml");
    let paper = config("paper.toml");
    let paper = paper.to_str().unwrap();
    run_in(d, &["analyze", "same.toml", "-o", "a.csv", "-q"]).code(0);
    run_in(d, &["analyze", "same.toml", "-o", "b.csv", "-q"]).code(0);
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let part = format!("p{k}.csv");
        run_in(d, &["analyze", paper, "--shard", &shard, "-o", &part, "-q"]).code(0);
    }
    run_in(d, &["simulate", paper, "--poses", "30", "-o", "m.csv"]).code(0);
    std::fs::write(
        d.join("truth.toml"),
        "frequency = 2.0\nsample_length = 0.2\ndiameter = 0.006\ncomplex_modulus = 90e9\nphase_deg = 10.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\nduration = 10.0\nsample_rate = 100.0\n",
    )
    .unwrap();
    run_in(d, &["simulate-dma", "truth.toml", "-o", "s.csv"]).code(0);
    let dma = [
        "--frequency",
        "2",
        "--sample-length",
        "0.2",
        "--diameter",
        "0.006",
    ];
    let cases: Vec<(Vec<&str>, &str, [&str; 2])> = vec![
        (
            vec!["analyze", "same.toml", "-o", "same.toml", "-q"],
            "same.toml",
            ["CONFIG", "-o"],
        ),
        (
            vec!["analyze", "same.toml", "-o", "./same.toml", "-q"],
            "same.toml",
            ["CONFIG", "-o"],
        ),
        (
            vec!["compare", "a.csv", "b.csv", "--report", "a.csv"],
            "a.csv",
            ["REFERENCE", "--report"],
        ),
        (
            vec!["merge", "p1.csv", "p2.csv", "p3.csv", "-o", "p1.csv"],
            "p1.csv",
            ["PART", "-o"],
        ),
        (
            vec![
                "merge",
                "p1.csv",
                "p2.csv",
                "p3.csv",
                "-o",
                "p2.csv.meta.json",
            ],
            "p2.csv.meta.json",
            ["sidecar", "-o"],
        ),
        (
            vec!["fit", paper, "m.csv", "--report", "m.csv"],
            "m.csv",
            ["MEASUREMENTS", "--report"],
        ),
        (
            [&["dma", "s.csv", "--report", "s.csv"][..], &dma[..]].concat(),
            "s.csv",
            ["SERIES", "--report"],
        ),
    ];
    for (args, victim, options) in cases {
        let before = std::fs::read(d.join(victim)).unwrap();
        let run = run_in(d, &args);
        run.code(2)
            .says(&[victim, options[0], options[1], "same file"]);
        assert_eq!(
            std::fs::read(d.join(victim)).unwrap(),
            before,
            "{args:?} changed {victim}"
        );
    }
    assert!(!listing(d).iter().any(|n| n.ends_with(".tmp")));
}

/// `analyze -o X --summary X` and `fit -o X --report X`: one output replaced the other.
#[test]
fn two_outputs_on_one_path_are_refused() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    run_in(d, &["simulate", "c.toml", "--poses", "30", "-o", "m.csv"]).code(0);
    std::fs::write(d.join("x"), "keep").unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    for args in [
        vec!["analyze", "c.toml", "-o", "x", "--summary", "x", "-q"],
        vec![
            "analyze",
            "c.toml",
            "-o",
            "new.csv",
            "--summary",
            "sub/../new.csv",
        ],
        vec!["fit", "c.toml", "m.csv", "-o", "x", "--report", "x"],
    ] {
        run_in(d, &args).code(2).says(&["same file", "overwrite"]);
        assert_eq!(std::fs::read_to_string(d.join("x")).unwrap(), "keep");
        assert!(!d.join("new.csv").exists());
    }
    // Devices that keep nothing may take several outputs.
    run_in(
        d,
        &[
            "analyze",
            "c.toml",
            "-o",
            "/dev/null",
            "--summary",
            "/dev/null",
            "-q",
        ],
    )
    .code(0);
}

/// `analyze p.toml -o existing.csv --plot /ro/pics` replaced `existing.csv`, then
/// failed on the picture directory.
#[test]
fn an_unusable_plot_directory_fails_the_run_before_any_output_is_replaced() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    std::fs::write(d.join("existing.csv"), "old").unwrap();
    std::fs::write(d.join("afile"), "").unwrap();
    // NB: a directory under a file cannot be created, whoever runs the test.
    run_in(
        d,
        &[
            "analyze",
            "c.toml",
            "-o",
            "existing.csv",
            "--summary",
            "s.json",
            "--plot",
            "afile/pics",
            "-q",
        ],
    )
    .code(2)
    .says(&["afile/pics"]);
    assert_eq!(
        std::fs::read_to_string(d.join("existing.csv")).unwrap(),
        "old"
    );
    assert_eq!(listing(d), ["afile", "c.toml", "existing.csv"]);
}

/// SIGINT during the plot phase exited 130 with the CSV replaced and some of the
/// pictures written: the outputs of a run must appear together or not at all.
#[cfg(unix)]
#[test]
fn an_interrupt_never_leaves_the_csv_without_its_pictures() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    let pics = d.join("pics");
    let mut child = Command::new(bin())
        .current_dir(d)
        .args(["analyze", "c.toml", "-o", "w.csv", "--plot", "pics", "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Interrupt as soon as the CSV is in place (the old code then drew the pictures)
    // or a picture is being drawn.
    let start = Instant::now();
    let exited = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        let drawing = std::fs::read_dir(&pics).is_ok_and(|r| r.count() > 0);
        if d.join("w.csv").exists() || drawing {
            break None;
        }
        assert!(start.elapsed() < TIMEOUT, "the run did not start writing");
        std::thread::sleep(Duration::from_millis(2));
    };
    if exited.is_none() {
        let killed = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
    }
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            panic!("the interrupted run did not end");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let csv = d.join("w.csv").exists();
    let pictures: Vec<String> = if pics.exists() {
        listing(&pics)
    } else {
        vec![]
    };
    assert!(
        !pictures.iter().any(|n| n.ends_with(".tmp")),
        "temporary files left: {pictures:?}"
    );
    match status.code() {
        Some(0) | Some(130) if csv => assert_eq!(pictures.len(), 8, "{pictures:?}"),
        Some(130) => assert!(pictures.is_empty(), "{pictures:?} without the CSV"),
        other => panic!("exit {other:?}"),
    }
    assert!(!listing(d).iter().any(|n| n.ends_with(".tmp")));
}

/// `pose ... > /dev/full` panicked (exit 101); `--help > /dev/full` exited 0.
#[test]
fn a_full_standard_output_is_an_error_not_a_panic() {
    if !has_dev_full() {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    run_in(d, &["analyze", "c.toml", "-o", "w.csv", "-q"]).code(0);
    for script in [
        r#""$CDPR" pose c.toml --at 0,0,0.4 > /dev/full"#,
        r#""$CDPR" pose c.toml --at 0,0,0.4 --json > /dev/full"#,
        r#""$CDPR" analyze c.toml -o - -q > /dev/full"#,
        r#""$CDPR" compare w.csv w.csv > /dev/full"#,
        r#""$CDPR" --help > /dev/full"#,
    ] {
        sh_in(d, script)
            .code(2)
            .says(&["standard output", "No space left"]);
    }
}

/// Any command with `2>/dev/full` panicked (exit 101) when it printed a message.
#[test]
fn a_full_standard_error_changes_no_exit_code() {
    if !has_dev_full() {
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    // A successful run stays successful (and writes its output)...
    let ok = sh_in(
        d,
        r#""$CDPR" analyze c.toml -o w.csv 2>/dev/full; echo "exit $?""#,
    );
    assert_eq!(ok.stdout.trim(), "exit 0", "{ok:#?}");
    assert!(d.join("w.csv").exists());
    // ...and a failing one keeps its own code.
    let bad = sh_in(
        d,
        r#""$CDPR" analyze nosuch.toml -o w2.csv 2>/dev/full; echo "exit $?""#,
    );
    assert_eq!(bad.stdout.trim(), "exit 2", "{bad:#?}");
}

/// `analyze -o - >&-` exited 0 having written nothing.
#[cfg(target_os = "linux")]
#[test]
fn a_closed_standard_output_is_an_error_not_a_silent_success() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    let run = sh_in(
        d,
        r#""$CDPR" analyze c.toml -o - -q >&- 2>err; echo "exit $?""#,
    );
    assert_eq!(run.stdout.trim(), "exit 2", "{run:#?}");
    let err = std::fs::read_to_string(d.join("err")).unwrap();
    assert!(err.contains("standard output is closed"), "{err}");
    // A command that does not write to standard output does not mind.
    let run = sh_in(
        d,
        r#""$CDPR" analyze c.toml -o w.csv -q >&-; echo "exit $?" >code"#,
    );
    assert_eq!(
        std::fs::read_to_string(d.join("code")).unwrap().trim(),
        "exit 0",
        "{run:#?}"
    );
}

/// A dangling symbolic link as the output was replaced by a regular file; the README
/// says the link stays: the output is written to the file it names.
#[cfg(unix)]
#[test]
fn a_dangling_symlink_output_is_written_through() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    std::fs::create_dir(d.join("results")).unwrap();
    std::os::unix::fs::symlink("results/w.csv", d.join("link.csv")).unwrap();
    run_in(d, &["analyze", "c.toml", "-o", "link.csv", "-q"]).code(0);
    let meta = std::fs::symlink_metadata(d.join("link.csv")).unwrap();
    assert!(meta.file_type().is_symlink(), "the link was replaced");
    let text = std::fs::read_to_string(d.join("results/w.csv")).unwrap();
    assert!(text.starts_with("x,y,z,"), "{text:.80}");
}

/// `--plot notadir` said only "File exists (os error 17)".
#[test]
fn plot_onto_a_file_says_it_is_not_a_directory() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    std::fs::write(d.join("notadir"), "").unwrap();
    run_in(
        d,
        &["analyze", "c.toml", "-o", "w.csv", "--plot", "notadir"],
    )
    .code(2)
    .says(&["notadir", "not a directory", "expected a directory"]);
    assert!(!d.join("w.csv").exists());
}

/// `--threads 100000` on 343 points ran past 120 s.
#[test]
fn threads_above_the_limit_are_refused() {
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    let start = Instant::now();
    run_in(
        d,
        &["analyze", "c.toml", "-o", "w.csv", "--threads", "100000"],
    )
    .code(2)
    .says(&["--threads", "at most 256"]);
    assert!(start.elapsed() < Duration::from_secs(10));
    assert!(!d.join("w.csv").exists());
    let at = |t: &str| {
        run_in(
            d,
            &["analyze", "c.toml", "-o", "w.csv", "-q", "--threads", t],
        )
    };
    at("257").code(2);
    let start = Instant::now();
    at("256").code(0);
    assert!(start.elapsed() < Duration::from_secs(10));
}

/// `analyze /dev/zero` read without a limit (300 MB/s, until memory ran out).
#[cfg(unix)]
#[test]
fn a_config_larger_than_the_limit_is_refused() {
    let dir = tempdir();
    let d = dir.path();
    let start = Instant::now();
    run_in(d, &["analyze", "/dev/zero", "-o", "w.csv"])
        .code(2)
        .says(&["/dev/zero", "larger than 16 MiB"]);
    assert!(start.elapsed() < Duration::from_secs(20));
    // A file just over the limit too, with the same message.
    let big = d.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len((16 << 20) + 1).unwrap();
    run_in(d, &["pose", "big.toml", "--at", "0,0,0.4"])
        .code(2)
        .says(&["big.toml", "larger than 16 MiB"]);
}

/// `analyze` without `-o` flooded a terminal with the CSV.
#[cfg(unix)]
#[test]
fn analyze_without_output_does_not_flood_a_terminal() {
    // NB: `script` gives the command a terminal as standard output.
    let script = Command::new("script").arg("--version").output();
    if !script.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: no `script` command to run under a terminal");
        return;
    }
    let dir = tempdir();
    let d = dir.path();
    small_config(d, "c.toml");
    let mut c = Command::new("script");
    c.current_dir(d).args([
        "-qec",
        &format!("'{}' analyze c.toml -q", bin().display()),
        "/dev/null",
    ]);
    let run = finish(c);
    assert_eq!(run.code, Some(2), "{run:#?}");
    assert!(run.stdout.contains("-o -"), "{run:#?}");
    assert!(!run.stdout.contains("x,y,z,feasible"), "{run:#?}");
    // Not a terminal: the CSV goes to standard output as before.
    let run = run_in(d, &["analyze", "c.toml", "-q"]);
    run.code(0);
    assert!(run.stdout.starts_with("x,y,z,feasible"));
}
