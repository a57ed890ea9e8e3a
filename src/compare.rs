//! Comparison of two voxel-map CSV files written by `analyze`.
//!
//! Rows are matched by position (coordinates rounded to 1 nm), not by order.
//! The comparison reports points present in one file only, feasibility flips,
//! status changes and, over the points feasible in both files, the largest
//! difference of `max_tension` and of every cable tension `t1..tN`. Further
//! numeric columns shared by both files are compared for information only.
//! A [`CompareReport`] gives the verdict ([`CompareReport::passed`]), a table
//! for a person ([`CompareReport::write_table`]) and a JSON value for scripts
//! ([`CompareReport::to_json`]). Unusable input is an [`Error`]: [`Error::Data`] naming
//! file, line and column, [`Error::Mismatch`] for maps of different robots.

use std::fs::File;
use std::io::{self, Read, Write};
use std::path::Path;

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::voxel_map::Table;
pub use crate::voxel_map::{PointStatus, Position, REQUIRED_COLUMNS};

/// Default absolute tension tolerance in newtons.
///
/// Tensions of a cable robot are typically 1 N to 10^4 N; 1 µN is far below
/// any physically meaningful change but above the floating-point noise of
/// printing and re-parsing a value, so the default flags any change of the
/// computation while tolerating round-off.
pub const DEFAULT_TENSION_TOL: f64 = 1e-6;

/// Default relative tension tolerance (a fraction of the larger magnitude).
///
/// 1e-9 of 10^4 N is 10 µN: a few units in the last printed digit of large
/// tensions, still far tighter than any solver tolerance.
pub const DEFAULT_REL_TOL: f64 = 1e-9;

/// Default number of feasibility flips allowed before the comparison fails.
pub const DEFAULT_MAX_FLIPS: usize = 0;

/// Most positions listed per category in the JSON report (the total count is
/// always given).
pub const JSON_POSITION_CAP: usize = 100;

/// Most positions listed per category in the summary table.
pub const TABLE_POSITION_CAP: usize = 5;

/// Tolerances and limits of a comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    /// Absolute tension tolerance in newtons.
    pub tension_tol: f64,
    /// Relative tension tolerance, a fraction of `max(|ref|, |new|)`.
    pub rel_tol: f64,
    /// Number of feasibility flips still accepted.
    pub max_flips: usize,
}

impl Default for CompareOptions {
    /// [`DEFAULT_TENSION_TOL`], [`DEFAULT_REL_TOL`] and [`DEFAULT_MAX_FLIPS`].
    fn default() -> Self {
        Self {
            tension_tol: DEFAULT_TENSION_TOL,
            rel_tol: DEFAULT_REL_TOL,
            max_flips: DEFAULT_MAX_FLIPS,
        }
    }
}

impl CompareOptions {
    /// The largest accepted `|a - b|`: `tension_tol + rel_tol * max(|a|, |b|)`.
    pub fn allowed(&self, a: f64, b: f64) -> f64 {
        self.tension_tol + self.rel_tol * a.abs().max(b.abs())
    }

    /// Whether two tensions agree within the tolerance.
    pub fn within(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= self.allowed(a, b)
    }

    fn validate(&self) -> Result<()> {
        for (name, value) in [("tension-tol", self.tension_tol), ("rel-tol", self.rel_tol)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::option(name, value, "expected a finite number >= 0"));
            }
        }
        Ok(())
    }
}

/// Facts about one input file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileSummary {
    /// The file's name as given.
    pub name: String,
    /// Number of grid points (data rows).
    pub points: usize,
    /// Number of cables (t1..tN columns).
    pub cables: usize,
    /// Number of feasible points.
    pub feasible: usize,
    /// The header's columns, in order.
    pub columns: Vec<String>,
}

/// A point whose status differs between the files.
#[derive(Debug, Clone, PartialEq)]
pub struct PointChange {
    /// Where.
    pub position: Position,
    /// Status in the reference file.
    pub reference: PointStatus,
    /// Status in the new file.
    pub new: PointStatus,
}

/// A point feasible in both files whose `worst_case` differs (informational).
#[derive(Debug, Clone, PartialEq)]
pub struct WorstCaseChange {
    /// Where.
    pub position: Position,
    /// Load case in the reference file.
    pub reference: String,
    /// Load case in the new file.
    pub new: String,
}

/// The values of one column at one point of both files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffPoint {
    /// Where.
    pub position: Position,
    /// Value in the reference file.
    pub reference: f64,
    /// Value in the new file.
    pub new: f64,
    /// `|reference - new|`.
    pub abs_diff: f64,
}

/// Comparison of a tension column (`max_tension` or `t<i>`) over the points
/// feasible in both files; part of the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnDiff {
    /// The column.
    pub column: String,
    /// Number of points compared.
    pub compared: usize,
    /// The point with the largest absolute difference (the first one in
    /// reference order on ties); `None` when every compared difference is 0.
    pub largest: Option<DiffPoint>,
    /// Number of points outside the tolerance.
    pub violations: usize,
    /// The point furthest outside the tolerance relative to the tolerance
    /// allowed there; `None` when there is no violation.
    pub worst_violation: Option<DiffPoint>,
}

impl ColumnDiff {
    /// Whether every compared point is within the tolerance.
    pub fn ok(&self) -> bool {
        self.violations == 0
    }
}

/// Comparison of a further numeric column shared by both files, over the
/// matched points where both files have a value; informational only.
#[derive(Debug, Clone, PartialEq)]
pub struct InfoColumnDiff {
    /// The column.
    pub column: String,
    /// Number of points compared.
    pub compared: usize,
    /// The point with the largest absolute difference; `None` when every
    /// compared difference is 0. Equal infinities count as equal; a finite value against
    /// an infinite one gives an infinite difference.
    pub largest: Option<DiffPoint>,
}

/// The outcome of comparing two voxel maps.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareReport {
    /// The reference file.
    pub reference: FileSummary,
    /// The new file.
    pub new: FileSummary,
    /// The tolerances used.
    pub options: CompareOptions,
    /// Number of positions present in both files.
    pub matched: usize,
    /// Number of positions feasible in both files.
    pub feasible_in_both: usize,
    /// Positions present only in the reference file, in its row order.
    pub only_in_ref: Vec<Position>,
    /// Positions present only in the new file, in its row order.
    pub only_in_new: Vec<Position>,
    /// Points feasible in one file and not in the other, in reference order.
    pub flips: Vec<PointChange>,
    /// Points not feasible in either file whose status differs (for example
    /// `infeasible` -> `solver_error`), in reference order. Flips are not
    /// counted here.
    pub status_changes: Vec<PointChange>,
    /// Number of points feasible in both whose `worst_case` differs.
    pub worst_case_changes: usize,
    /// The first [`JSON_POSITION_CAP`] of those points.
    pub worst_case_examples: Vec<WorstCaseChange>,
    /// `max_tension` then `t1..tN`.
    pub columns: Vec<ColumnDiff>,
    /// Further numeric columns present in both files, in reference order.
    pub info_columns: Vec<InfoColumnDiff>,
    /// Columns present only in the reference file.
    pub columns_only_in_ref: Vec<String>,
    /// Columns present only in the new file.
    pub columns_only_in_new: Vec<String>,
    /// Further columns present in both files but not numeric in both; not compared.
    pub text_columns: Vec<String>,
}

/// Compares two voxel-map CSV files on disk.
///
/// Errors name the file as given by `reference` or `new`.
pub fn compare_files(reference: &Path, new: &Path, opts: &CompareOptions) -> Result<CompareReport> {
    let ref_name = reference.display().to_string();
    let new_name = new.display().to_string();
    let open = |path: &Path, name: &str| {
        File::open(path).map_err(|source| Error::Io {
            action: "cannot read",
            path: name.to_string(),
            source,
        })
    };
    let r = open(reference, &ref_name)?;
    let n = open(new, &new_name)?;
    compare_readers(&ref_name, r, &new_name, n, opts)
}

/// Compares two voxel maps read from `reference` and `new`; the names are used
/// in messages and in the report.
pub fn compare_readers(
    ref_name: &str,
    reference: impl Read,
    new_name: &str,
    new: impl Read,
    opts: &CompareOptions,
) -> Result<CompareReport> {
    opts.validate()?;
    let r = Table::read(ref_name, reference)?;
    let n = Table::read(new_name, new)?;
    if r.cables != n.cables {
        return Err(Error::Mismatch(format!(
            "cable counts differ: {} has {rc} cables (t1..t{rc}), {} has {nc} (t1..t{nc}): expected the same robot in both files",
            r.name,
            n.name,
            rc = r.cables,
            nc = n.cables
        )));
    }
    Ok(compare_tables(&r, &n, opts))
}

/// Facts about one file, for the report.
fn file_summary(t: &Table) -> FileSummary {
    FileSummary {
        name: t.name.clone(),
        points: t.positions.len(),
        cables: t.cables,
        feasible: t
            .status
            .iter()
            .filter(|s| **s == PointStatus::Feasible)
            .count(),
        columns: t.header.clone(),
    }
}

/// Running maximum of one column's differences.
struct Tracker {
    compared: usize,
    largest: Option<DiffPoint>,
    violations: usize,
    worst_violation: Option<(f64, DiffPoint)>,
}

impl Tracker {
    fn new() -> Self {
        Self {
            compared: 0,
            largest: None,
            violations: 0,
            worst_violation: None,
        }
    }

    fn add(&mut self, position: Position, a: f64, b: f64) -> DiffPoint {
        let abs_diff = if a == b { 0.0 } else { (a - b).abs() };
        let abs_diff = if abs_diff.is_nan() {
            f64::INFINITY
        } else {
            abs_diff
        };
        let p = DiffPoint {
            position,
            reference: a,
            new: b,
            abs_diff,
        };
        self.compared += 1;
        if abs_diff > self.largest.map_or(0.0, |l| l.abs_diff) {
            self.largest = Some(p);
        }
        p
    }

    fn check(&mut self, p: DiffPoint, opts: &CompareOptions) {
        if opts.within(p.reference, p.new) {
            return;
        }
        self.violations += 1;
        let allowed = opts.allowed(p.reference, p.new);
        let ratio = if allowed > 0.0 {
            p.abs_diff / allowed
        } else {
            f64::INFINITY
        };
        if self.worst_violation.is_none_or(|(r, _)| ratio > r) {
            self.worst_violation = Some((ratio, p));
        }
    }
}

fn compare_tables(r: &Table, n: &Table, opts: &CompareOptions) -> CompareReport {
    let n_required = 1 + r.cables;
    // Further columns shared by both files: (name, ref value index, new value index).
    let mut info_cols = Vec::new();
    let mut text_columns = Vec::new();
    for (ri, name) in r.value_names.iter().enumerate().skip(n_required) {
        if let Some(ni) = n.value_names.iter().position(|c| c == name) {
            if r.extra_numeric[ri - n_required] && n.extra_numeric[ni - n_required] {
                info_cols.push((name.clone(), ri, ni));
            } else {
                text_columns.push(name.clone());
            }
        }
    }
    let only_in = |a: &Table, b: &Table| -> Vec<String> {
        a.header
            .iter()
            .filter(|c| !b.header.contains(c))
            .cloned()
            .collect()
    };

    let mut trackers: Vec<Tracker> = (0..n_required).map(|_| Tracker::new()).collect();
    let mut info_trackers: Vec<Tracker> = info_cols.iter().map(|_| Tracker::new()).collect();
    let mut only_in_ref = Vec::new();
    let mut flips = Vec::new();
    let mut status_changes = Vec::new();
    let mut worst_case_changes = 0;
    let mut worst_case_examples = Vec::new();
    let mut matched = 0;
    let mut feasible_in_both = 0;

    for (i, key) in r.keys.iter().enumerate() {
        let pos = r.positions[i];
        let Some(&j) = n.index.get(key) else {
            only_in_ref.push(pos);
            continue;
        };
        matched += 1;
        let (rs, ns) = (r.status[i], n.status[j]);
        let (rf, nf) = (rs == PointStatus::Feasible, ns == PointStatus::Feasible);
        let change = PointChange {
            position: pos,
            reference: rs,
            new: ns,
        };
        if rf != nf {
            flips.push(change);
        } else if rs != ns {
            status_changes.push(change);
        }
        if rf && nf {
            feasible_in_both += 1;
            for (c, t) in trackers.iter_mut().enumerate() {
                let p = t.add(pos, r.value(i, c), n.value(j, c));
                t.check(p, opts);
            }
            let (rw, nw) = (
                &r.worst_case_names[r.worst_case[i] as usize],
                &n.worst_case_names[n.worst_case[j] as usize],
            );
            if rw != nw {
                worst_case_changes += 1;
                if worst_case_examples.len() < JSON_POSITION_CAP {
                    worst_case_examples.push(WorstCaseChange {
                        position: pos,
                        reference: rw.clone(),
                        new: nw.clone(),
                    });
                }
            }
        }
        for ((_, ri, ni), t) in info_cols.iter().zip(info_trackers.iter_mut()) {
            let (a, b) = (r.value(i, *ri), n.value(j, *ni));
            if !a.is_nan() && !b.is_nan() {
                t.add(pos, a, b);
            }
        }
    }
    let only_in_new = n
        .keys
        .iter()
        .zip(&n.positions)
        .filter(|(k, _)| !r.index.contains_key(*k))
        .map(|(_, p)| *p)
        .collect();

    let columns = trackers
        .into_iter()
        .zip(&r.value_names)
        .map(|(t, name)| ColumnDiff {
            column: name.clone(),
            compared: t.compared,
            largest: t.largest,
            violations: t.violations,
            worst_violation: t.worst_violation.map(|(_, p)| p),
        })
        .collect();
    let info_columns = info_trackers
        .into_iter()
        .zip(info_cols)
        .map(|(t, (name, _, _))| InfoColumnDiff {
            column: name,
            compared: t.compared,
            largest: t.largest,
        })
        .collect();

    CompareReport {
        reference: file_summary(r),
        new: file_summary(n),
        options: *opts,
        matched,
        feasible_in_both,
        only_in_ref,
        only_in_new,
        flips,
        status_changes,
        worst_case_changes,
        worst_case_examples,
        columns,
        info_columns,
        columns_only_in_ref: only_in(r, n),
        columns_only_in_new: only_in(n, r),
        text_columns,
    }
}

fn points(n: usize) -> String {
    if n == 1 {
        "1 point".to_string()
    } else {
        format!("{n} points")
    }
}

fn fmt_pos(p: &Position) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v:.3e}")
    }
}

fn json_pos(p: &Position) -> Value {
    json!(p)
}

fn json_positions(list: &[Position]) -> Value {
    json!({
        "count": list.len(),
        "positions": list.iter().take(JSON_POSITION_CAP).map(json_pos).collect::<Vec<_>>(),
        "truncated": list.len() > JSON_POSITION_CAP,
    })
}

fn json_changes(list: &[PointChange]) -> Value {
    json!({
        "count": list.len(),
        "points": list
            .iter()
            .take(JSON_POSITION_CAP)
            .map(|c| json!({
                "position": json_pos(&c.position),
                "reference": c.reference.name(),
                "new": c.new.name(),
            }))
            .collect::<Vec<_>>(),
        "truncated": list.len() > JSON_POSITION_CAP,
    })
}

fn json_diff(p: &Option<DiffPoint>) -> Value {
    match p {
        None => Value::Null,
        Some(p) => json!({
            "position": json_pos(&p.position),
            "reference": p.reference,
            "new": p.new,
            "abs_diff": p.abs_diff,
        }),
    }
}

fn json_file(f: &FileSummary) -> Value {
    json!({
        "file": f.name,
        "points": f.points,
        "feasible": f.feasible,
        "cables": f.cables,
        "columns": f.columns,
    })
}

/// Writes `rows` as left-aligned columns (numbers right-aligned), two spaces apart.
fn write_rows(out: &mut impl Write, rows: &[Vec<String>], right: &[bool]) -> io::Result<()> {
    let ncol = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..ncol)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            if c > 0 {
                line.push_str("  ");
            }
            let w = widths[c];
            if right.get(c).copied().unwrap_or(false) {
                line.push_str(&format!("{cell:>w$}"));
            } else {
                line.push_str(&format!("{cell:<w$}"));
            }
        }
        writeln!(out, "{}", line.trim_end())?;
    }
    Ok(())
}

impl CompareReport {
    /// Whether the new file matches the reference within tolerance: no point
    /// in one file only, at most `max_flips` flips, no status change and every
    /// tension column within tolerance.
    pub fn passed(&self) -> bool {
        self.failures().is_empty()
    }

    /// Process exit code: 0 when [`passed`](Self::passed), 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        if self.passed() {
            0
        } else {
            1
        }
    }

    /// The reasons the comparison fails, one sentence each; empty when it passes.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if !self.only_in_ref.is_empty() {
            f.push(format!(
                "{} only in the reference",
                points(self.only_in_ref.len())
            ));
        }
        if !self.only_in_new.is_empty() {
            f.push(format!(
                "{} only in the new file",
                points(self.only_in_new.len())
            ));
        }
        if self.flips.len() > self.options.max_flips {
            f.push(format!(
                "feasibility flips: {} (allowed {})",
                self.flips.len(),
                self.options.max_flips
            ));
        }
        if !self.status_changes.is_empty() {
            f.push(format!("status changes: {}", self.status_changes.len()));
        }
        for c in self.columns.iter().filter(|c| !c.ok()) {
            f.push(format!(
                "{}: {} outside tolerance",
                c.column,
                points(c.violations)
            ));
        }
        f
    }

    /// Writes the summary table for a person, ending with the verdict line.
    pub fn write_table(&self, out: &mut impl Write) -> io::Result<()> {
        let (r, n) = (&self.reference, &self.new);
        writeln!(out, "reference: {}", r.name)?;
        writeln!(out, "new:       {}", n.name)?;
        writeln!(out)?;
        let s = |v: usize| v.to_string();
        let counts = vec![
            vec![String::new(), "reference".into(), "new".into()],
            vec!["points".into(), s(r.points), s(n.points)],
            vec!["feasible points".into(), s(r.feasible), s(n.feasible)],
            vec!["cables".into(), s(r.cables), s(n.cables)],
            vec!["matched".into(), s(self.matched)],
            vec!["feasible in both".into(), s(self.feasible_in_both)],
            vec!["only in reference".into(), s(self.only_in_ref.len())],
            vec!["only in new".into(), s(self.only_in_new.len())],
            vec![
                "feasibility flips".into(),
                s(self.flips.len()),
                format!("(allowed {})", self.options.max_flips),
            ],
            vec!["status changes".into(), s(self.status_changes.len())],
            vec![
                "worst_case changes".into(),
                s(self.worst_case_changes),
                "(informational)".into(),
            ],
        ];
        write_rows(out, &counts, &[false, true, false])?;

        let list = |out: &mut dyn Write, title: &str, items: Vec<String>| -> io::Result<()> {
            if items.is_empty() {
                return Ok(());
            }
            writeln!(out, "{title}:")?;
            for item in items.iter().take(TABLE_POSITION_CAP) {
                writeln!(out, "  {item}")?;
            }
            if items.len() > TABLE_POSITION_CAP {
                writeln!(out, "  ... and {} more", items.len() - TABLE_POSITION_CAP)?;
            }
            Ok(())
        };
        let changes = |v: &[PointChange]| -> Vec<String> {
            v.iter()
                .map(|c| {
                    format!(
                        "{}: {} -> {}",
                        fmt_pos(&c.position),
                        c.reference.name(),
                        c.new.name()
                    )
                })
                .collect()
        };
        list(
            out,
            "only in reference",
            self.only_in_ref.iter().map(fmt_pos).collect(),
        )?;
        list(
            out,
            "only in new",
            self.only_in_new.iter().map(fmt_pos).collect(),
        )?;
        list(out, "feasibility flips", changes(&self.flips))?;
        list(out, "status changes", changes(&self.status_changes))?;
        list(
            out,
            "worst_case changes",
            self.worst_case_examples
                .iter()
                .map(|c| format!("{}: {} -> {}", fmt_pos(&c.position), c.reference, c.new))
                .collect(),
        )?;

        writeln!(out)?;
        writeln!(
            out,
            "tensions over {} points feasible in both; tolerance |ref - new| <= {} N + {} * max(|ref|, |new|)",
            self.feasible_in_both,
            fmt_num(self.options.tension_tol),
            fmt_num(self.options.rel_tol)
        )?;
        let mut rows = vec![vec![
            "column".to_string(),
            "largest diff".into(),
            "at (x, y, z)".into(),
            "tolerance".into(),
            "outside".into(),
            "result".into(),
        ]];
        for c in &self.columns {
            let (diff, at, tol) = match &c.largest {
                Some(p) => (
                    fmt_num(p.abs_diff),
                    fmt_pos(&p.position),
                    fmt_num(self.options.allowed(p.reference, p.new)),
                ),
                None if c.compared > 0 => ("0".into(), "-".into(), "-".into()),
                None => ("-".into(), "-".into(), "-".into()),
            };
            let result = if c.ok() { "ok" } else { "FAIL" };
            rows.push(vec![
                c.column.clone(),
                diff,
                at,
                tol,
                s(c.violations),
                result.into(),
            ]);
        }
        write_rows(out, &rows, &[false, true, false, true, true, false])?;
        for c in self.columns.iter().filter(|c| !c.ok()) {
            if let Some(p) = &c.worst_violation {
                writeln!(
                    out,
                    "{}: furthest outside tolerance at {}: ref {} new {} (diff {}, tolerance {})",
                    c.column,
                    fmt_pos(&p.position),
                    p.reference,
                    p.new,
                    fmt_num(p.abs_diff),
                    fmt_num(self.options.allowed(p.reference, p.new))
                )?;
            }
        }

        if !self.info_columns.is_empty() {
            writeln!(out)?;
            writeln!(
                out,
                "informational, not part of the verdict (matched points where both have a value):"
            )?;
            let mut rows = vec![vec![
                "column".to_string(),
                "largest diff".into(),
                "at (x, y, z)".into(),
                "compared".into(),
            ]];
            for c in &self.info_columns {
                let (diff, at) = match &c.largest {
                    Some(p) => (fmt_num(p.abs_diff), fmt_pos(&p.position)),
                    None if c.compared > 0 => ("0".into(), "-".into()),
                    None => ("-".into(), "-".into()),
                };
                rows.push(vec![c.column.clone(), diff, at, s(c.compared)]);
            }
            write_rows(out, &rows, &[false, true, false, true])?;
        }
        let names = |out: &mut dyn Write, title: &str, v: &[String]| -> io::Result<()> {
            if !v.is_empty() {
                writeln!(out, "{title}: {}", v.join(", "))?;
            }
            Ok(())
        };
        writeln!(out)?;
        names(out, "columns only in reference", &self.columns_only_in_ref)?;
        names(out, "columns only in new", &self.columns_only_in_new)?;
        names(out, "shared text columns, not compared", &self.text_columns)?;

        let failures = self.failures();
        if failures.is_empty() {
            writeln!(out, "verdict: PASS (within tolerance)")
        } else {
            writeln!(out, "verdict: FAIL (regression): {}", failures.join("; "))
        }
    }

    /// The report as JSON for scripts: counts, position lists (at most
    /// [`JSON_POSITION_CAP`] each, with the total count), per-column largest
    /// differences, the tolerances used and the verdict. Infinite differences
    /// of informational columns appear as `null`.
    pub fn to_json(&self) -> Value {
        let passed = self.passed();
        json!({
            "verdict": if passed { "pass" } else { "fail" },
            "passed": passed,
            "exit_code": self.exit_code(),
            "failures": self.failures(),
            "tolerances": {
                "tension_tol": self.options.tension_tol,
                "rel_tol": self.options.rel_tol,
                "max_flips": self.options.max_flips,
            },
            "reference": json_file(&self.reference),
            "new": json_file(&self.new),
            "matched": self.matched,
            "feasible_in_both": self.feasible_in_both,
            "only_in_ref": json_positions(&self.only_in_ref),
            "only_in_new": json_positions(&self.only_in_new),
            "flips": json_changes(&self.flips),
            "status_changes": json_changes(&self.status_changes),
            "worst_case_changes": {
                "count": self.worst_case_changes,
                "points": self.worst_case_examples.iter().map(|c| json!({
                    "position": json_pos(&c.position),
                    "reference": c.reference,
                    "new": c.new,
                })).collect::<Vec<_>>(),
                "truncated": self.worst_case_changes > self.worst_case_examples.len(),
            },
            "columns": self.columns.iter().map(|c| json!({
                "column": c.column,
                "compared": c.compared,
                "largest": json_diff(&c.largest),
                "allowed_at_largest": c.largest.map(|p| self.options.allowed(p.reference, p.new)),
                "violations": c.violations,
                "worst_violation": json_diff(&c.worst_violation),
                "ok": c.ok(),
            })).collect::<Vec<_>>(),
            "informational_columns": self.info_columns.iter().map(|c| json!({
                "column": c.column,
                "compared": c.compared,
                "largest": json_diff(&c.largest),
            })).collect::<Vec<_>>(),
            "columns_only_in_ref": self.columns_only_in_ref,
            "columns_only_in_new": self.columns_only_in_new,
            "text_columns": self.text_columns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "x,y,z,feasible,status,max_tension,worst_case,t1,t2";
    const XS: [&str; 3] = ["-0.3", "0", "0.3"];
    const YS: [&str; 2] = ["-0.1", "0.1"];

    /// One row; tensions are written only for a feasible point.
    fn row(x: &str, y: &str, status: &str, t: &[f64]) -> String {
        let feasible = status == "feasible";
        let (max, worst, ts) = if feasible {
            let max = t.iter().copied().fold(f64::MIN, f64::max);
            let ts: Vec<String> = t.iter().map(|v| v.to_string()).collect();
            (max.to_string(), "[+x-y+z]".to_string(), ts.join(","))
        } else {
            (String::new(), String::new(), vec![""; t.len()].join(","))
        };
        format!("{x},{y},0.25,{feasible},{status},{max},{worst},{ts}")
    }

    /// A 3 x 2 grid at z = 0.25 with two cables; (0.3, 0.1) is infeasible.
    fn rows() -> Vec<String> {
        let mut out = Vec::new();
        for (i, x) in XS.iter().enumerate() {
            for (j, y) in YS.iter().enumerate() {
                let k = (2 * i + j) as f64;
                let status = if *x == "0.3" && *y == "0.1" {
                    "infeasible"
                } else {
                    "feasible"
                };
                out.push(row(x, y, status, &[10.0 + k, 20.5 + k]));
            }
        }
        out
    }

    fn csv(header: &str, rows: &[String]) -> String {
        let mut s = format!("{header}\n");
        for r in rows {
            s.push_str(r);
            s.push('\n');
        }
        s
    }

    fn run_with(a: &str, b: &str, opts: &CompareOptions) -> Result<CompareReport> {
        compare_readers("ref.csv", a.as_bytes(), "new.csv", b.as_bytes(), opts)
    }

    fn run(a: &str, b: &str) -> Result<CompareReport> {
        run_with(a, b, &CompareOptions::default())
    }

    fn table(r: &CompareReport) -> String {
        let mut out = Vec::new();
        r.write_table(&mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    fn column<'a>(r: &'a CompareReport, name: &str) -> &'a ColumnDiff {
        r.columns.iter().find(|c| c.column == name).unwrap()
    }

    /// Replaces the row at (x, y) with `new_row`.
    fn replace(rows: &mut [String], x: &str, y: &str, new_row: String) {
        let prefix = format!("{x},{y},");
        let r = rows.iter_mut().find(|r| r.starts_with(&prefix)).unwrap();
        *r = new_row;
    }

    fn base() -> String {
        csv(HEADER, &rows())
    }

    #[test]
    fn identical_grids_pass() {
        let r = run(&base(), &base()).unwrap();
        assert!(r.passed(), "{}", table(&r));
        assert_eq!(r.exit_code(), 0);
        assert_eq!((r.reference.points, r.new.points, r.matched), (6, 6, 6));
        assert_eq!(r.feasible_in_both, 5);
        assert_eq!(r.reference.cables, 2);
        assert!(r.only_in_ref.is_empty() && r.only_in_new.is_empty());
        assert!(r.flips.is_empty() && r.status_changes.is_empty());
        let names: Vec<&str> = r.columns.iter().map(|c| c.column.as_str()).collect();
        assert_eq!(names, ["max_tension", "t1", "t2"]);
        for c in &r.columns {
            assert!(c.ok());
            assert_eq!(c.compared, 5);
            assert_eq!(c.largest, None, "no difference anywhere");
        }
        let t = table(&r);
        assert!(
            t.trim_end().ends_with("verdict: PASS (within tolerance)"),
            "{t}"
        );
        let j = r.to_json();
        assert_eq!(j["verdict"], "pass");
        assert_eq!(j["exit_code"], 0);
        assert_eq!(j["matched"], 6);
        assert_eq!(j["tolerances"]["tension_tol"], DEFAULT_TENSION_TOL);
    }

    #[test]
    fn flipped_point_fails_and_names_it() {
        let mut new = rows();
        replace(
            &mut new,
            "-0.3",
            "-0.1",
            row("-0.3", "-0.1", "infeasible", &[0.0, 0.0]),
        );
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(!r.passed());
        assert_eq!(r.exit_code(), 1);
        assert_eq!(
            r.flips,
            vec![PointChange {
                position: [-0.3, -0.1, 0.25],
                reference: PointStatus::Feasible,
                new: PointStatus::Infeasible,
            }]
        );
        assert!(r.status_changes.is_empty(), "a flip is not a status change");
        let t = table(&r);
        assert!(
            t.contains("(-0.3, -0.1, 0.25): feasible -> infeasible"),
            "{t}"
        );
        assert!(t.contains("verdict: FAIL"), "{t}");
        let j = r.to_json();
        assert_eq!(j["flips"]["count"], 1);
        assert_eq!(
            j["flips"]["points"][0]["position"],
            json!([-0.3, -0.1, 0.25])
        );

        let lenient = CompareOptions {
            max_flips: 1,
            ..CompareOptions::default()
        };
        let r = run_with(&base(), &csv(HEADER, &new), &lenient).unwrap();
        assert!(r.passed(), "one flip is allowed with max_flips = 1");
    }

    #[test]
    fn tension_shift_beyond_tolerance_fails_naming_column_and_position() {
        let mut new = rows();
        // k = 3 at (0, 0.1): t1 = 13, t2 = 23.5.
        replace(
            &mut new,
            "0",
            "0.1",
            row("0", "0.1", "feasible", &[13.0, 23.5 + 1e-3]),
        );
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(!r.passed());
        let t2 = column(&r, "t2");
        assert!(!t2.ok());
        assert_eq!(t2.violations, 1);
        let p = t2.largest.unwrap();
        assert_eq!(p.position, [0.0, 0.1, 0.25]);
        assert!((p.abs_diff - 1e-3).abs() < 1e-9);
        assert_eq!(t2.worst_violation.unwrap().position, [0.0, 0.1, 0.25]);
        assert!(column(&r, "t1").ok());
        assert!(!column(&r, "max_tension").ok(), "t2 is the largest tension");
        assert!(r.failures().iter().any(|f| f.starts_with("t2:")));
        let t = table(&r);
        let line = t.lines().find(|l| l.starts_with("t2 ")).unwrap();
        assert!(
            line.contains("(0, 0.1, 0.25)") && line.ends_with("FAIL"),
            "{t}"
        );
        let j = r.to_json();
        assert_eq!(j["verdict"], "fail");
        assert_eq!(j["columns"][2]["column"], "t2");
        assert_eq!(j["columns"][2]["ok"], false);
        assert_eq!(
            j["columns"][2]["largest"]["position"],
            json!([0.0, 0.1, 0.25])
        );
    }

    #[test]
    fn shift_within_tolerance_passes() {
        let mut new = rows();
        replace(
            &mut new,
            "0.3",
            "-0.1",
            row("0.3", "-0.1", "feasible", &[14.0 + 5e-7, 24.5]),
        );
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(r.passed(), "{}", table(&r));
        let p = column(&r, "t1").largest.unwrap();
        assert_eq!(p.position, [0.3, -0.1, 0.25]);
        assert!(p.abs_diff > 0.0 && p.abs_diff <= DEFAULT_TENSION_TOL);

        // A looser absolute tolerance, and a relative one, accept larger shifts.
        replace(
            &mut new,
            "0.3",
            "-0.1",
            row("0.3", "-0.1", "feasible", &[14.0 + 5e-4, 24.5]),
        );
        assert!(!run(&base(), &csv(HEADER, &new)).unwrap().passed());
        let ci = CompareOptions {
            tension_tol: 1e-3,
            ..CompareOptions::default()
        };
        assert!(run_with(&base(), &csv(HEADER, &new), &ci).unwrap().passed());
        let rel = CompareOptions {
            tension_tol: 0.0,
            rel_tol: 1e-4,
            max_flips: 0,
        };
        assert!(run_with(&base(), &csv(HEADER, &new), &rel)
            .unwrap()
            .passed());
    }

    #[test]
    fn missing_row_fails_and_is_named() {
        let mut new = rows();
        new.retain(|r| !r.starts_with("0,-0.1,"));
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(!r.passed());
        assert_eq!(r.only_in_ref, vec![[0.0, -0.1, 0.25]]);
        assert!(r.only_in_new.is_empty());
        assert_eq!(r.matched, 5);
        let t = table(&r);
        assert!(t.contains("only in reference:\n  (0, -0.1, 0.25)"), "{t}");
        assert_eq!(r.to_json()["only_in_ref"]["count"], 1);

        // The other way round it is only in the new file.
        let r = run(&csv(HEADER, &new), &base()).unwrap();
        assert!(!r.passed());
        assert_eq!(r.only_in_new, vec![[0.0, -0.1, 0.25]]);
    }

    #[test]
    fn reordered_and_reformatted_rows_pass() {
        let mut new = rows();
        new.reverse();
        // The same coordinates written differently still match.
        let new: Vec<String> = new
            .into_iter()
            .map(|r| {
                r.replacen("0.1,", "0.10000000000000001,", 1)
                    .replacen("-0.3,", "-3e-1,", 1)
            })
            .collect();
        assert!(new
            .iter()
            .any(|r| r.starts_with("-3e-1,0.10000000000000001,")));
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(r.passed(), "{}", table(&r));
        assert_eq!(r.matched, 6);
    }

    #[test]
    fn different_cable_counts_are_an_error() {
        let three = "x,y,z,feasible,status,max_tension,worst_case,t1,t2,t3\n\
                     0,0,0.25,true,feasible,3,a,1,2,3\n";
        let e = run(&base(), three).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(matches!(e, Error::Mismatch(_)), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("ref.csv has 2 cables") && msg.contains("new.csv has 3"),
            "{msg}"
        );
    }

    #[test]
    fn unparsable_number_names_file_line_and_column() {
        let mut new = rows();
        // Row 2 is (-0.3, 0.1) with t1 = 11; write a letter into it.
        assert!(new[1].ends_with(",11,21.5"));
        new[1] = new[1].replace(",11,21.5", ",1x1,21.5");
        let e = run(&base(), &csv(HEADER, &new)).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        match &e {
            Error::Data {
                file,
                line,
                column,
                problem,
                ..
            } => {
                assert_eq!((file.as_str(), *line), ("new.csv", Some(3)));
                assert_eq!(column.as_deref(), Some("t1"));
                assert_eq!(problem, "cannot parse \"1x1\"");
            }
            other => panic!("wrong error: {other}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("new.csv:3: column `t1`"), "{msg}");
        assert!(msg.contains("expected"), "{msg}");
    }

    #[test]
    fn non_finite_values_are_an_error() {
        for (col, bad) in [("t1", "NaN"), ("x", "inf"), ("max_tension", "-inf")] {
            let mut new = rows();
            let good = row("-0.3", "-0.1", "feasible", &[10.0, 20.5]);
            assert_eq!(new[0], good);
            new[0] = match col {
                "t1" => good.replace(",10,", &format!(",{bad},")),
                "x" => good.replacen("-0.3", bad, 1),
                _ => good.replace(",20.5,[", &format!(",{bad},[")),
            };
            let e = run(&base(), &csv(HEADER, &new)).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            match &e {
                Error::Data {
                    line,
                    column,
                    expected,
                    ..
                } => {
                    assert_eq!((*line, column.as_deref()), (Some(2), Some(col)), "{e}");
                    assert_eq!(expected, "a finite number");
                }
                other => panic!("wrong error for {col}={bad}: {other}"),
            }
        }
    }

    #[test]
    fn duplicate_position_is_an_error() {
        let mut new = rows();
        // Same position within 1 nm, written differently.
        new.push(row("-0.30000000001", "0.1", "feasible", &[1.0, 2.0]));
        let e = run(&base(), &csv(HEADER, &new)).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        match &e {
            Error::Data {
                file,
                line,
                column,
                problem,
                ..
            } => {
                assert_eq!((file.as_str(), *line), ("new.csv", Some(8)));
                assert_eq!(column.as_deref(), Some("x,y,z"));
                assert!(problem.ends_with("already appears on line 3"), "{e}");
            }
            other => panic!("wrong error: {other}"),
        }
        assert!(e.to_string().contains("new.csv:8: columns x,y,z"), "{e}");
    }

    #[test]
    fn status_change_fails() {
        let mut new = rows();
        replace(
            &mut new,
            "0.3",
            "0.1",
            row("0.3", "0.1", "solver_error", &[0.0, 0.0]),
        );
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(!r.passed());
        assert!(r.flips.is_empty());
        assert_eq!(
            r.status_changes,
            vec![PointChange {
                position: [0.3, 0.1, 0.25],
                reference: PointStatus::Infeasible,
                new: PointStatus::SolverError,
            }]
        );
        let t = table(&r);
        assert!(
            t.contains("(0.3, 0.1, 0.25): infeasible -> solver_error"),
            "{t}"
        );
        assert_eq!(
            r.to_json()["status_changes"]["points"][0]["new"],
            "solver_error"
        );
    }

    #[test]
    fn extra_columns_are_tolerated_and_reported() {
        // The reference has cable lengths; the new file has lengths and more.
        let ref_header = format!("{HEADER},l1,l2");
        let new_header = format!("{HEADER},min_tension,cause,detail,l1,l2");
        let ref_rows: Vec<String> = rows().iter().map(|r| format!("{r},1.5,2.5")).collect();
        let new_rows: Vec<String> = rows()
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let l1 = if i == 4 { 1.5 + 0.01 } else { 1.5 };
                format!("{r},7,ok,\"a, b\",{l1},2.5")
            })
            .collect();
        let r = run(&csv(&ref_header, &ref_rows), &csv(&new_header, &new_rows)).unwrap();
        assert!(r.passed(), "{}", table(&r));
        assert_eq!(r.columns_only_in_new, ["min_tension", "cause", "detail"]);
        assert!(r.columns_only_in_ref.is_empty());
        let names: Vec<&str> = r.info_columns.iter().map(|c| c.column.as_str()).collect();
        assert_eq!(names, ["l1", "l2"]);
        let l1 = r.info_columns[0].largest.unwrap();
        assert_eq!(l1.position, [0.3, -0.1, 0.25]);
        assert!((l1.abs_diff - 0.01).abs() < 1e-12);
        assert_eq!(r.info_columns[0].compared, 6);
        let t = table(&r);
        assert!(
            t.contains("columns only in new: min_tension, cause, detail"),
            "{t}"
        );
        assert!(t.contains("informational"), "{t}");
        let j = r.to_json();
        assert_eq!(j["informational_columns"][0]["column"], "l1");
        assert_eq!(
            j["columns_only_in_new"],
            json!(["min_tension", "cause", "detail"])
        );

        // A text column shared by both is listed as not compared.
        let both = format!("{HEADER},cause");
        let with_cause: Vec<String> = rows().iter().map(|r| format!("{r},ok")).collect();
        let r = run(&csv(&both, &with_cause), &csv(&both, &with_cause)).unwrap();
        assert!(r.passed());
        assert_eq!(r.text_columns, ["cause"]);
        assert!(r.info_columns.is_empty());
    }

    #[test]
    fn comments_are_skipped_and_counted_in_line_numbers() {
        let mut s = String::from("# generated\n");
        s.push_str(&base());
        s.insert_str(s.find("-0.3,0.1").unwrap(), "# a note\n");
        let r = run(&base(), &s).unwrap();
        assert!(r.passed(), "{}", table(&r));
        let bad = s.replace("-0.3,0.1,", "-0.3,zz,");
        match run(&base(), &bad).unwrap_err() {
            Error::Data { line, column, .. } => {
                assert_eq!((line, column.as_deref()), (Some(5), Some("y")))
            }
            other => panic!("wrong error: {other}"),
        }
    }

    #[test]
    fn unusable_headers_and_rows_are_errors() {
        let e = run("", &base()).unwrap_err();
        assert!(
            matches!(e, Error::Data { ref file, line: None, ref problem, .. } if file == "ref.csv" && problem == "no header line"),
            "{e}"
        );

        let no_status = base().replace(",status,", ",state,");
        let e = run(&base(), &no_status).unwrap_err();
        assert!(
            matches!(e, Error::Data { ref problem, line: Some(1), .. } if problem == "the header has no column `status`"),
            "{e}"
        );

        let gap = "x,y,z,feasible,status,max_tension,worst_case,t1,t3\n";
        let e = run(gap, &base()).unwrap_err();
        assert!(
            matches!(e, Error::Data { ref problem, .. } if problem == "the header has no column `t2`"),
            "{e}"
        );

        let dup = format!("{HEADER},t1\n");
        let e = run(&dup, &base()).unwrap_err();
        assert!(
            matches!(e, Error::Data { ref problem, .. } if problem == "column `t1` appears twice in the header"),
            "{e}"
        );

        let short = base().replace(",20.5,[+x-y+z],10,20.5", ",20.5,[+x-y+z],10");
        let e = run(&base(), &short).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Data {
                    line: Some(2),
                    ref problem,
                    ref expected,
                    ..
                } if problem == "the row has 8 fields" && expected.starts_with("9,")
            ),
            "{e}"
        );

        let empty_tension = base().replacen(",10,20.5", ",,20.5", 1);
        let e = run(&base(), &empty_tension).unwrap_err();
        assert!(
            matches!(e, Error::Data { line: Some(2), ref column, .. } if column.as_deref() == Some("t1")),
            "{e}"
        );

        let contradiction = base().replacen("true,feasible", "true,infeasible", 1);
        let e = run(&base(), &contradiction).unwrap_err();
        assert!(
            matches!(e, Error::Data { line: Some(2), ref problem, .. } if problem.contains("contradicts")),
            "{e}"
        );

        let bad_status = base().replacen("false,infeasible", "false,unknown", 1);
        let e = run(&base(), &bad_status).unwrap_err();
        assert!(
            matches!(e, Error::Data { ref column, .. } if column.as_deref() == Some("status")),
            "{e}"
        );

        let negative = CompareOptions {
            tension_tol: -1.0,
            ..CompareOptions::default()
        };
        let e = run_with(&base(), &base(), &negative).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Option {
                    name: "tension-tol",
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn missing_file_is_an_error_naming_it() {
        let opts = CompareOptions::default();
        let missing = Path::new("no-such-dir/ref.csv");
        let e = compare_files(missing, missing, &opts).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(matches!(e, Error::Io { .. }));
        assert!(
            e.to_string().starts_with("cannot read no-such-dir/ref.csv"),
            "{e}"
        );
    }

    #[test]
    fn json_position_lists_are_capped() {
        let n = JSON_POSITION_CAP + 5;
        let extra: Vec<String> = (0..n)
            .map(|i| {
                row(
                    &format!("{}", 1.0 + i as f64 * 0.01),
                    "0",
                    "feasible",
                    &[1.0, 2.0],
                )
            })
            .collect();
        let mut new = rows();
        new.extend(extra);
        let r = run(&base(), &csv(HEADER, &new)).unwrap();
        assert!(!r.passed());
        assert_eq!(r.only_in_new.len(), n);
        let j = r.to_json();
        assert_eq!(j["only_in_new"]["count"], n);
        assert_eq!(j["only_in_new"]["truncated"], true);
        assert_eq!(
            j["only_in_new"]["positions"].as_array().unwrap().len(),
            JSON_POSITION_CAP
        );
        let t = table(&r);
        assert!(
            t.contains(&format!("... and {} more", n - TABLE_POSITION_CAP)),
            "{t}"
        );
    }
}
