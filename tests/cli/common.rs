//! Helpers: paths relative to the crate root, running the binary, and reading the
//! voxel-map CSV it writes.

use assert_cmd::Command;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The crate root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A config shipped in `configs/`.
pub fn config(name: &str) -> PathBuf {
    root().join("configs").join(name)
}

/// A test fixture in `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("tests").join("fixtures").join(name)
}

/// A fresh temporary directory (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("cannot create a temporary directory")
}

/// What one run of the binary did.
#[derive(Debug)]
pub struct Outcome {
    /// The exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Outcome {
    fn describe(&self) -> String {
        let mut out = self.stdout.clone();
        if out.len() > 3000 {
            let mut cut = 3000;
            while !out.is_char_boundary(cut) {
                cut -= 1;
            }
            out.truncate(cut);
            out.push_str("...");
        }
        format!(
            "exit code {:?}\n--- stderr\n{}\n--- stdout\n{}",
            self.code, self.stderr, out
        )
    }

    /// Asserts the exit code, and that nothing panicked.
    #[track_caller]
    pub fn code(&self, expected: i32) -> &Self {
        assert_eq!(
            self.code,
            Some(expected),
            "expected exit code {expected}\n{}",
            self.describe()
        );
        self.no_panic()
    }

    /// Asserts that the process did not panic.
    #[track_caller]
    pub fn no_panic(&self) -> &Self {
        assert!(
            !self.stderr.contains("panicked") && self.code != Some(101),
            "the process panicked\n{}",
            self.describe()
        );
        self
    }

    /// Asserts that standard error contains every one of `needles`.
    #[track_caller]
    pub fn stderr_has(&self, needles: &[&str]) -> &Self {
        for n in needles {
            assert!(
                self.stderr.contains(n),
                "standard error does not mention {n:?}\n{}",
                self.describe()
            );
        }
        self
    }

    /// Asserts that standard output contains every one of `needles`.
    #[track_caller]
    pub fn stdout_has(&self, needles: &[&str]) -> &Self {
        for n in needles {
            assert!(
                self.stdout.contains(n),
                "standard output does not mention {n:?}\n{}",
                self.describe()
            );
        }
        self
    }
}

/// Runs `cdpr-wfw` with `args`.
pub fn cdpr<I, S>(args: I) -> Outcome
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    cdpr_in(Path::new("."), args)
}

/// Runs `cdpr-wfw` with `args` in the directory `dir`.
pub fn cdpr_in<I, S>(dir: &Path, args: I) -> Outcome
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let output = Command::cargo_bin("cdpr-wfw")
        .expect("the cdpr-wfw binary is built")
        .env("RUST_BACKTRACE", "0")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("cannot run cdpr-wfw");
    Outcome {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

/// Runs `analyze CONFIG -o <tempdir>/out.csv EXTRA...`; returns the outcome and the CSV
/// text if the file was written.
pub fn analyze(config: &Path, extra: &[&str]) -> (Outcome, Option<String>) {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    let mut args: Vec<&OsStr> = vec![
        OsStr::new("analyze"),
        config.as_os_str(),
        OsStr::new("-o"),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    let outcome = cdpr(&args);
    let csv = std::fs::read_to_string(&out).ok();
    (outcome, csv)
}

/// Runs `analyze` and asserts it succeeded; returns stderr and the CSV text.
#[track_caller]
pub fn analyze_ok(config: &Path, extra: &[&str]) -> (Outcome, String) {
    let (outcome, csv) = analyze(config, extra);
    outcome.code(0);
    let csv = csv.unwrap_or_else(|| panic!("exit 0 but no output file\n{outcome:?}"));
    (outcome, csv)
}

/// The default run of `configs/paper.toml`, made once and shared by the tests.
pub struct PaperRun {
    /// Standard error of the run.
    pub stderr: String,
    /// The CSV it wrote.
    pub csv: String,
    /// The CSV parsed.
    pub map: VoxelMap,
}

/// The shared default run of `configs/paper.toml`.
pub fn paper_run() -> &'static PaperRun {
    static RUN: OnceLock<PaperRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let (outcome, csv) = analyze_ok(&config("paper.toml"), &[]);
        PaperRun {
            stderr: outcome.stderr.clone(),
            map: VoxelMap::parse(&csv),
            csv,
        }
    })
}

/// A voxel-map CSV: the header and the data rows as text fields.
#[derive(Debug, Clone)]
pub struct VoxelMap {
    /// Column names.
    pub header: Vec<String>,
    /// Data rows.
    pub rows: Vec<Vec<String>>,
}

impl VoxelMap {
    /// Parses CSV text (panics on malformed CSV: the tool must write valid CSV).
    pub fn parse(text: &str) -> VoxelMap {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .expect("a CSV header")
            .iter()
            .map(str::to_string)
            .collect();
        let rows = reader
            .records()
            .map(|r| {
                r.expect("a well-formed CSV row")
                    .iter()
                    .map(str::to_string)
                    .collect()
            })
            .collect();
        VoxelMap { header, rows }
    }

    /// Index of column `name`.
    #[track_caller]
    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// Field `name` of row `row`.
    #[track_caller]
    pub fn get(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }

    /// Field `name` of row `row` as a number.
    #[track_caller]
    pub fn num(&self, row: usize, name: &str) -> f64 {
        let s = self.get(row, name);
        s.parse()
            .unwrap_or_else(|_| panic!("row {row}, column {name}: {s:?} is not a number"))
    }

    /// Number of cable columns `t1..tN`.
    pub fn cables(&self) -> usize {
        (1..)
            .take_while(|i| self.header.iter().any(|h| *h == format!("t{i}")))
            .count()
    }

    /// True if row `row` is feasible.
    #[track_caller]
    pub fn feasible(&self, row: usize) -> bool {
        match self.get(row, "feasible") {
            "true" => true,
            "false" => false,
            other => panic!("row {row}: feasible is {other:?}"),
        }
    }

    /// Number of feasible rows.
    pub fn feasible_count(&self) -> usize {
        (0..self.rows.len()).filter(|&r| self.feasible(r)).count()
    }

    /// The row at position `(x, y, z)` (within 1e-9 m).
    pub fn find(&self, p: [f64; 3]) -> Option<usize> {
        (0..self.rows.len()).find(|&r| {
            ["x", "y", "z"]
                .iter()
                .zip(p)
                .all(|(c, v)| (self.num(r, c) - v).abs() < 1e-9)
        })
    }
}

/// The names of the files in `dir`, sorted.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("cannot list the directory")
        .map(|e| {
            e.expect("a directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// Simulates `poses` samples of the fixture `truth` with generator seed `seed` and
/// 0.1 mm length noise into `dir/meas.csv`; asserts it succeeded.
pub fn simulate(dir: &Path, truth: &str, poses: usize, seed: u64) -> PathBuf {
    let meas = dir.join("meas.csv");
    cdpr([
        "simulate".as_ref(),
        fixture(truth).as_os_str(),
        "--poses".as_ref(),
        poses.to_string().as_ref(),
        "--seed".as_ref(),
        seed.to_string().as_ref(),
        "--noise-length".as_ref(),
        "1e-4".as_ref(),
        "-o".as_ref(),
        meas.as_os_str(),
    ])
    .code(0);
    meas
}
