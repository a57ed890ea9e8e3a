//! Outputs appear only when complete: a failing run leaves no file and no temporary
//! file behind, and leaves an existing output as it was.

use super::common::{cdpr, config, fixture, listing, tempdir};
use std::path::Path;

/// Runs `analyze CONFIG -o DIR/out.csv EXTRA...`; returns the exit code.
fn run_into(dir: &Path, config: &Path, extra: &[&str]) -> super::common::Outcome {
    let out = dir.join("out.csv");
    let mut args = vec![
        "analyze".to_string(),
        config.display().to_string(),
        "-o".to_string(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    cdpr(args)
}

#[track_caller]
fn assert_no_temporary_files(dir: &Path) {
    let names = listing(dir);
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with(".cdpr-wfw-") || n.ends_with(".tmp")),
        "temporary files left in the output directory: {names:?}"
    );
}

#[test]
fn bad_config_leaves_no_file() {
    let dir = tempdir();
    run_into(dir.path(), &fixture("many-errors.toml"), &[]).code(2);
    assert_eq!(listing(dir.path()), Vec::<String>::new());
}

#[test]
fn bad_set_leaves_no_file() {
    let dir = tempdir();
    run_into(
        dir.path(),
        &config("paper.toml"),
        &["--set", "grid.stepp=0.05"],
    )
    .code(2);
    assert_eq!(listing(dir.path()), Vec::<String>::new());
}

#[test]
fn failing_run_leaves_an_existing_output_untouched() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "precious\n").unwrap();
    run_into(dir.path(), &fixture("tension-order.toml"), &[]).code(2);
    run_into(
        dir.path(),
        &config("paper.toml"),
        &["--set", "nosuch.key=1"],
    )
    .code(2);
    run_into(dir.path(), &config("paper.toml"), &["--threads", "0"]).code(2);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious\n");
    assert_eq!(listing(dir.path()), ["out.csv"]);
}

/// A run that fails once points are being written removes its temporary file.
#[test]
fn run_aborted_while_writing_leaves_no_file() {
    let dir = tempdir();
    let out = run_into(dir.path(), &fixture("huge-grid.toml"), &[]);
    assert_ne!(out.code, Some(0), "{out:?}");
    assert_eq!(listing(dir.path()), Vec::<String>::new());
}

/// When the summary cannot be written the run fails, so it must not replace the CSV.
#[test]
fn unwritable_summary_leaves_the_csv_untouched() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "precious\n").unwrap();
    let summary = dir.path().join("nosuch").join("summary.json");
    run_into(
        dir.path(),
        &config("paper.toml"),
        &["--summary", summary.to_str().unwrap()],
    )
    .code(2)
    .stderr_has(&["summary.json"]);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious\n");
    assert_eq!(listing(dir.path()), ["out.csv"]);
}

#[test]
fn successful_run_leaves_only_its_outputs() {
    let dir = tempdir();
    let summary = dir.path().join("summary.json");
    run_into(
        dir.path(),
        &fixture("small.toml"),
        &["--summary", summary.to_str().unwrap()],
    )
    .code(0);
    assert_eq!(listing(dir.path()), ["out.csv", "summary.json"]);
    assert_no_temporary_files(dir.path());
}

#[test]
fn successful_run_replaces_an_existing_output() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "old\n").unwrap();
    run_into(dir.path(), &fixture("small.toml"), &[]).code(0);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("x,y,z,"), "{text}");
    assert_eq!(listing(dir.path()), ["out.csv"]);
}

/// The output gets the permissions of any file the user creates (the umask), not the
/// private mode of a temporary file.
#[cfg(unix)]
#[test]
fn output_has_ordinary_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir();
    let reference = dir.path().join("reference");
    std::fs::write(&reference, "").unwrap();
    run_into(dir.path(), &fixture("small.toml"), &[]).code(0);
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(
        format!("{:o}", mode(&dir.path().join("out.csv"))),
        format!("{:o}", mode(&reference)),
        "mode of the output vs. a file created with the same umask"
    );
}

/// An output that is not a regular file (here a named pipe, as for `/dev/null` or a
/// shell's `>(...)`) is written in place; renaming a temporary file over it would
/// replace the pipe, or a device, by a regular file.
#[cfg(unix)]
#[test]
fn output_to_a_named_pipe_is_written_in_place() {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let dir = tempdir();
    let pipe = dir.path().join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&pipe).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("SKIP: mkfifo is not available");
        return;
    }
    let reader = {
        let pipe = pipe.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            std::fs::File::open(pipe)
                .unwrap()
                .read_to_string(&mut text)
                .unwrap();
            text
        })
    };
    let outcome = cdpr([
        "analyze".as_ref(),
        fixture("small.toml").as_os_str(),
        "-o".as_ref(),
        pipe.as_os_str(),
    ]);
    outcome.code(0);
    // NB: checked before joining: had the pipe been replaced, the reader would wait
    // for a writer forever.
    assert!(
        std::fs::symlink_metadata(&pipe)
            .unwrap()
            .file_type()
            .is_fifo(),
        "the pipe was replaced"
    );
    assert_eq!(listing(dir.path()), ["pipe"]);
    let text = reader.join().unwrap();
    assert!(text.starts_with("x,y,z,"), "{text}");
    assert!(text.lines().count() > 1, "{text}");
}

/// An output path that is a symbolic link replaces the file it points to and keeps
/// the link.
#[cfg(unix)]
#[test]
fn output_through_a_symbolic_link_replaces_the_linked_file() {
    let dir = tempdir();
    let real = dir.path().join("real.csv");
    let link = dir.path().join("link.csv");
    std::fs::write(&real, "old\n").unwrap();
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    cdpr([
        "analyze".as_ref(),
        fixture("small.toml").as_os_str(),
        "-o".as_ref(),
        link.as_os_str(),
    ])
    .code(0);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(&real).unwrap();
    assert!(text.starts_with("x,y,z,"), "{text}");
    assert_eq!(listing(dir.path()), ["link.csv", "real.csv"]);
}

/// `-o /dev/stdout` with standard output redirected to a file: the file gets the map and
/// `/dev/stdout` stays what it was.
#[cfg(target_os = "linux")]
#[test]
fn output_to_dev_stdout_redirected_to_a_file() {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    let before = std::fs::symlink_metadata("/dev/stdout").map(|m| m.file_type());
    let status = std::process::Command::new(assert_cmd::cargo::cargo_bin("cdpr-wfw"))
        .args(["analyze", "--quiet", "-o", "/dev/stdout"])
        .arg(fixture("small.toml"))
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("x,y,z,"), "{text}");
    assert_eq!(listing(dir.path()), ["out.csv"]);
    let after = std::fs::symlink_metadata("/dev/stdout").map(|m| m.file_type());
    assert_eq!(format!("{before:?}"), format!("{after:?}"));
}

/// An interrupted run (SIGINT, as from Ctrl-C, or SIGTERM) exits 130 and leaves no
/// temporary file and no output behind.
#[cfg(unix)]
#[test]
fn interrupted_run_leaves_nothing_behind() {
    for signal in ["-INT", "-TERM"] {
        let dir = tempdir();
        let out = dir.path().join("out.csv");
        // NB: 27 M points: far longer than the wait for the temporary file below.
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("cdpr-wfw"))
            .args(["analyze", "--quiet", "--set", "grid.step=0.002", "-o"])
            .arg(&out)
            .arg(config("paper.toml"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while listing(dir.path()).is_empty() {
            if started.elapsed().as_secs() >= 60 {
                let _ = child.kill();
                panic!("no temporary output appeared");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let killed = std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(130), "{signal}: {stderr}");
        assert!(stderr.contains("interrupted"), "{stderr}");
        assert_eq!(listing(dir.path()), Vec::<String>::new(), "{signal}");
    }
}
