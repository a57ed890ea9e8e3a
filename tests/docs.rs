//! The documentation cannot go stale: every command quoted in README.md and docs/*.md
//! with a `$ ` prompt is run, and the output lines quoted under it must be what it prints.
//!
//! The rules a document follows:
//! - a quoted session is an indented (4 spaces) or fenced block whose lines start with
//!   `$ ` (a command) or are the lines that command prints (stdout and stderr together,
//!   in order); the next `$ ` line or the end of the block ends them;
//! - the commands of one document run in order, in one temporary directory that sees the
//!   repository's `configs/`, `tests/` and `examples/`, so a later command may read what
//!   an earlier one wrote; `cdpr-wfw` is the binary under test;
//! - quoted lines must be consecutive lines of the output, except that a line `...` skips
//!   any number of lines and `...` inside a line matches any text;
//! - a summary's timing (`0.004 s, 92940 points/s, 2 threads`) varies from run to run and
//!   is compared as `[time]`, which a document may also write.

use std::path::{Path, PathBuf};
use std::process::Command;

/// One quoted command and the output lines quoted under it.
#[derive(Debug)]
struct Session {
    /// Where it is quoted: `FILE:LINE`.
    at: String,
    command: String,
    expected: Vec<String>,
}

/// The quoted sessions of the markdown `text` of `file`.
fn sessions(file: &str, text: &str) -> Vec<Session> {
    let mut out: Vec<Session> = Vec::new();
    let mut fenced = false;
    let mut open = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            open = false;
            continue;
        }
        let body = if fenced {
            Some(line)
        } else {
            line.strip_prefix("    ")
        };
        let Some(body) = body else {
            open = false;
            continue;
        };
        if let Some(command) = body.strip_prefix("$ ") {
            out.push(Session {
                at: format!("{file}:{}", n + 1),
                command: command.to_string(),
                expected: Vec::new(),
            });
            open = true;
        } else if open && !body.trim().is_empty() {
            if let Some(s) = out.last_mut() {
                s.expected.push(body.trim_end().to_string());
            }
        } else {
            open = false;
        }
    }
    out
}

/// `line` with a summary's timing segment replaced by `[time]`.
fn normalise(line: &str) -> String {
    let timing = |seg: &str| {
        let words: Vec<&str> = seg.split_whitespace().collect();
        words.len() == 6
            && words[0].parse::<f64>().is_ok()
            && words[1] == "s,"
            && words[2].parse::<f64>().is_ok()
            && words[3] == "points/s,"
            && words[4].parse::<u64>().is_ok()
            && (words[5] == "thread" || words[5] == "threads")
    };
    line.split("; ")
        .map(|seg| if timing(seg) { "[time]" } else { seg })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Whether the output line `actual` is the quoted line `expected` (`...` matching any
/// text), both normalised.
fn matches(expected: &str, actual: &str) -> bool {
    let (expected, actual) = (normalise(expected), normalise(actual.trim_end()));
    let pieces: Vec<&str> = expected.split("...").collect();
    if pieces.len() == 1 {
        return expected == actual;
    }
    let (first, last) = (pieces[0], pieces[pieces.len() - 1]);
    if !actual.starts_with(first) || actual.len() < first.len() + last.len() {
        return false;
    }
    let mut rest = &actual[first.len()..];
    for piece in &pieces[1..pieces.len() - 1] {
        match rest.find(piece) {
            Some(i) => rest = &rest[i + piece.len()..],
            None => return false,
        }
    }
    rest.ends_with(last)
}

/// Why the quoted lines are not in `output`, or `None` if they are.
fn mismatch(expected: &[String], output: &str) -> Option<String> {
    let lines: Vec<&str> = output.lines().collect();
    let mut at = 0;
    let mut skipping = true; // the first quoted line may come after others
    for e in expected {
        if e.trim() == "..." {
            skipping = true;
            continue;
        }
        let found = if skipping {
            (at..lines.len()).find(|&i| matches(e, lines[i]))
        } else {
            (at < lines.len() && matches(e, lines[at])).then_some(at)
        };
        match found {
            Some(i) => {
                at = i + 1;
                skipping = false;
            }
            None => {
                let got = lines.get(at).copied().unwrap_or("(end of output)");
                return Some(format!("expected\n  {e}\ngot\n  {got}"));
            }
        }
    }
    None
}

/// The repository root.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The documents: README.md and every docs/*.md.
fn documents() -> Vec<PathBuf> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ is readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    docs.insert(0, root().join("README.md"));
    docs
}

/// Runs `command` with `sh` in `dir`, `cdpr-wfw` first on the path; stdout and stderr
/// together.
fn run(command: &str, dir: &Path) -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_cdpr-wfw"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let output = Command::new("sh")
        .arg("-c")
        .arg(format!("{command} 2>&1"))
        .current_dir(dir)
        .env("PATH", path)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("sh runs");
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// The programs a quoted command may start with: the binary and text tools that make
/// its inputs (never cargo: the test runs inside a build).
const RUNNABLE: &[&str] = &[
    "cdpr-wfw", "sed", "grep", "cat", "head", "tail", "echo", "printf",
];

#[test]
fn every_quoted_command_prints_what_the_docs_say() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for doc in documents() {
        let name = doc.strip_prefix(root()).unwrap().display().to_string();
        let text = std::fs::read_to_string(&doc).unwrap();
        let sessions = sessions(&name, &text);
        if sessions.is_empty() {
            continue;
        }
        let dir = tempfile::tempdir().unwrap();
        for sub in ["configs", "tests", "examples"] {
            std::os::unix::fs::symlink(root().join(sub), dir.path().join(sub)).unwrap();
        }
        for s in &sessions {
            let program = s.command.split_whitespace().next().unwrap_or("");
            if !RUNNABLE.contains(&program) {
                failures.push(format!(
                    "{}: `$ {}`: only {RUNNABLE:?} are run here; quote other commands without the `$ ` prompt",
                    s.at, s.command
                ));
                continue;
            }
            let output = run(&s.command, dir.path());
            checked += 1;
            if let Some(why) = mismatch(&s.expected, &output) {
                failures.push(format!(
                    "{}: `$ {}`: {why}\nwhole output:\n{output}",
                    s.at, s.command
                ));
            }
        }
    }
    assert!(checked >= 5, "only {checked} quoted commands found");
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_quoting_rules_hold() {
    let text = "intro\n\n    $ echo a\n    a\n\n    b\n\n```text\n$ x\n1\n...\n3\n```\n";
    let s = sessions("t.md", text);
    assert_eq!(s.len(), 2);
    assert_eq!(
        (s[0].command.as_str(), s[0].expected.clone()),
        ("echo a", vec!["a".to_string()])
    );
    assert_eq!(s[1].expected, ["1", "...", "3"]);
    assert_eq!(s[1].at, "t.md:9");
    // Timing is variable; the rest is not.
    assert!(matches(
        "343 points; 0.004 s, 92940 points/s, 2 threads",
        "343 points; 0.101 s, 3396 points/s, 1 thread"
    ));
    assert!(matches(
        "343 points; [time]",
        "343 points; 0.1 s, 3 points/s, 2 threads"
    ));
    assert!(!matches(
        "343 points; [time]",
        "342 points; 0.1 s, 3 points/s, 2 threads"
    ));
    assert!(matches("a ... c", "a b b c"));
    assert!(!matches("a ... c", "a b b d"));
    assert!(matches("x; ...", "x; y; z"));
    // Consecutive unless skipped.
    let e = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert!(mismatch(&e(&["1", "3"]), "0\n1\n3\n").is_none());
    assert!(mismatch(&e(&["1", "3"]), "1\n2\n3\n").is_some());
    assert!(mismatch(&e(&["1", "...", "3"]), "1\n2\n3\n").is_none());
    assert!(mismatch(&e(&["4"]), "1\n2\n3\n").is_some());
}

/// The README is a guide: what it is, install, the two commands, your own robot, a tour,
/// where to read more. Reference material goes to docs/.
#[test]
fn the_readme_stays_a_guide() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(
        lines <= 400,
        "README.md has {lines} lines: move reference material to docs/reference.md"
    );
}
