//! The checked reader of the voxel-map CSV, for every command that reads one
//! (`compare`, `plot`, `export`): the same checks (header, field counts, numbers,
//! status, duplicate positions) and the same messages, naming file, line and column
//! ([`Error::Data`]).

use super::{parse_status, PointStatus};
use crate::error::{Error, Result};
use crate::margin::Closure;
use std::collections::{HashMap, HashSet};
use std::io::{self, BufRead, BufReader, Read};

/// Columns every voxel map must have, besides the cable tensions `t1..tN`.
pub const REQUIRED_COLUMNS: [&str; 7] = [
    "x",
    "y",
    "z",
    "feasible",
    "status",
    "max_tension",
    "worst_case",
];

/// The column of the wrench-closure verdict (`[analysis] condition = "wrench_closure"`).
pub const CLOSURE_COLUMN: &str = "wrench_closure";

/// Every wrench-closure verdict, for reading them back by name.
const CLOSURES: [Closure; 4] = [
    Closure::Closed,
    Closure::Open,
    Closure::RankDeficient,
    Closure::Uncertain,
];

/// Coordinates are matched after rounding to this many units per metre (1 nm).
const POSITION_SCALE: f64 = 1e9;

/// Largest coordinate magnitude in metres that can be keyed in nanometres.
const MAX_COORDINATE: f64 = 9.0e9;

/// A grid position (x, y, z) in metres, as parsed from the file.
pub type Position = [f64; 3];

/// A voxel map as read and checked: column by column, one entry per row in file
/// order.
pub(crate) struct Table {
    pub(crate) name: String,
    pub(crate) header: Vec<String>,
    pub(crate) cables: usize,
    /// Names of the value columns: `max_tension`, `t1..tN`, then the extras.
    pub(crate) value_names: Vec<String>,
    /// Per extra column: every non-empty value parsed as a number.
    pub(crate) extra_numeric: Vec<bool>,
    /// Row-major values, `value_names.len()` per row; NaN where empty.
    pub(crate) values: Vec<f64>,
    pub(crate) status: Vec<PointStatus>,
    pub(crate) worst_case: Vec<u32>,
    pub(crate) worst_case_names: Vec<String>,
    pub(crate) positions: Vec<Position>,
    pub(crate) keys: Vec<[i64; 3]>,
    pub(crate) index: HashMap<[i64; 3], usize>,
    pub(crate) lines: Vec<u64>,
    /// The `wrench_closure` verdict per row, when the map has the column (`None` where
    /// the field is empty).
    pub(crate) closure: Option<Vec<Option<Closure>>>,
}

impl Table {
    pub(crate) fn stride(&self) -> usize {
        self.value_names.len()
    }

    pub(crate) fn value(&self, row: usize, col: usize) -> f64 {
        self.values[row * self.stride() + col]
    }

    /// Reads and checks a voxel map; `name` is used in messages.
    pub(crate) fn read(name: &str, input: impl Read) -> Result<Table> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(LineFilter::new(BufReader::new(input)));
        let headers = match rdr.headers() {
            Ok(h) => h.clone(),
            Err(e) => return Err(csv_error(name, rdr.get_ref(), e)),
        };
        if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
            return Err(Error::data(
                name,
                None,
                None,
                "no header line",
                "a CSV header starting x,y,z,feasible,status,max_tension,worst_case,t1,...",
            ));
        }
        let header_line = rdr.get_ref().line_of(0);
        let header: Vec<String> = headers.iter().map(str::to_string).collect();

        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (i, h) in header.iter().enumerate() {
            if by_name.insert(h.as_str(), i).is_some() {
                return Err(Error::data(
                    name,
                    Some(header_line),
                    None,
                    format!("column `{h}` appears twice in the header"),
                    "each column once",
                ));
            }
        }
        let missing = |column: String| {
            Error::data(
                name,
                Some(header_line),
                None,
                format!("the header has no column `{column}`"),
                "x,y,z,feasible,status,max_tension,worst_case and t1..tN",
            )
        };
        let mut req = [0usize; 7];
        for (slot, col) in req.iter_mut().zip(REQUIRED_COLUMNS) {
            *slot = *by_name.get(col).ok_or_else(|| missing(col.to_string()))?;
        }
        let [ix, iy, iz, ifeas, istatus, imax, iworst] = req;

        let cables = header
            .iter()
            .filter_map(|h| cable_number(h))
            .max()
            .unwrap_or(0);
        if cables == 0 {
            return Err(missing("t1".to_string()));
        }
        let mut cable_idx = Vec::with_capacity(cables);
        for i in 1..=cables {
            let col = format!("t{i}");
            cable_idx.push(*by_name.get(col.as_str()).ok_or_else(|| missing(col))?);
        }

        let known: HashSet<usize> = req.iter().chain(cable_idx.iter()).copied().collect();
        let extra_idx: Vec<usize> = (0..header.len()).filter(|i| !known.contains(i)).collect();

        let mut value_idx = vec![imax];
        value_idx.extend(&cable_idx);
        let n_required = value_idx.len();
        value_idx.extend(&extra_idx);
        let value_names: Vec<String> = value_idx.iter().map(|&i| header[i].clone()).collect();

        let mut table = Table {
            name: name.to_string(),
            header: header.clone(),
            cables,
            extra_numeric: vec![true; extra_idx.len()],
            value_names,
            values: Vec::new(),
            status: Vec::new(),
            worst_case: Vec::new(),
            worst_case_names: Vec::new(),
            positions: Vec::new(),
            keys: Vec::new(),
            index: HashMap::new(),
            lines: Vec::new(),
            closure: None,
        };
        let iclosure = by_name.get(CLOSURE_COLUMN).copied();
        if iclosure.is_some() {
            table.closure = Some(Vec::new());
        }
        let mut worst_ids: HashMap<String, u32> = HashMap::new();

        let mut rec = csv::StringRecord::new();
        loop {
            match rdr.read_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => return Err(csv_error(name, rdr.get_ref(), e)),
            }
            let line = rec
                .position()
                .map_or(0, |p| rdr.get_ref().line_of(p.record()));
            let field = |i: usize| rec.get(i).unwrap_or("");
            let parse_err = |col: usize, expected: &'static str| {
                Error::data(
                    name,
                    Some(line),
                    Some(&header[col]),
                    format!("cannot parse {:?}", field(col)),
                    expected,
                )
            };
            let finite = |col: usize, expected: &'static str| -> Result<f64> {
                let v: f64 = field(col).parse().map_err(|_| parse_err(col, expected))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(Error::data(
                        name,
                        Some(line),
                        Some(&header[col]),
                        format!("value {:?} is not finite", field(col)),
                        "a finite number",
                    ))
                }
            };

            let mut pos = [0.0; 3];
            let mut key = [0i64; 3];
            for (k, &col) in [ix, iy, iz].iter().enumerate() {
                let v = finite(col, "a coordinate in metres (a decimal number)")?;
                if v.abs() >= MAX_COORDINATE {
                    return Err(parse_err(col, "a coordinate below 9e9 m in magnitude"));
                }
                pos[k] = v;
                key[k] = (v * POSITION_SCALE).round() as i64;
            }

            let feasible = match field(ifeas) {
                s if s.eq_ignore_ascii_case("true") => true,
                s if s.eq_ignore_ascii_case("false") => false,
                _ => return Err(parse_err(ifeas, "`true` or `false`")),
            };
            let status = parse_status(field(istatus)).ok_or_else(|| {
                parse_err(
                    istatus,
                    "one of feasible, infeasible, invalid_pose, solver_error, interference",
                )
            })?;
            if feasible != (status == PointStatus::Feasible) {
                return Err(Error::data(
                    name,
                    Some(line),
                    Some(&header[istatus]),
                    format!(
                        "status `{}` contradicts feasible = {feasible}",
                        status.name()
                    ),
                    "status `feasible` exactly when feasible is true",
                ));
            }

            for (k, &col) in value_idx.iter().enumerate() {
                let s = field(col);
                let v = if k < n_required {
                    if s.is_empty() {
                        if feasible {
                            return Err(parse_err(
                                col,
                                "a tension in newtons (the point is feasible)",
                            ));
                        }
                        f64::NAN
                    } else {
                        finite(col, "a tension in newtons (a decimal number)")?
                    }
                } else if s.is_empty() {
                    f64::NAN
                } else {
                    match s.parse::<f64>() {
                        Ok(v) => v,
                        Err(_) => {
                            table.extra_numeric[k - n_required] = false;
                            f64::NAN
                        }
                    }
                };
                table.values.push(v);
            }

            let worst = field(iworst);
            if feasible && worst.is_empty() {
                return Err(parse_err(
                    iworst,
                    "a load-case name (the point is feasible)",
                ));
            }
            let id = match worst_ids.get(worst) {
                Some(&id) => id,
                None => {
                    let id = table.worst_case_names.len() as u32;
                    table.worst_case_names.push(worst.to_string());
                    worst_ids.insert(worst.to_string(), id);
                    id
                }
            };

            let row = table.positions.len();
            if let Some(&first) = table.index.get(&key) {
                return Err(Error::data(
                    name,
                    Some(line),
                    Some("x,y,z"),
                    format!(
                        "position ({}, {}, {}) already appears on line {}",
                        pos[0], pos[1], pos[2], table.lines[first]
                    ),
                    "each position once",
                ));
            }
            table.index.insert(key, row);
            table.keys.push(key);
            table.positions.push(pos);
            table.status.push(status);
            table.worst_case.push(id);
            table.lines.push(line);
            if let (Some(col), Some(closure)) = (iclosure, table.closure.as_mut()) {
                let s = field(col);
                let verdict = if s.is_empty() {
                    None
                } else {
                    Some(
                        CLOSURES
                            .into_iter()
                            .find(|c| c.name() == s)
                            .ok_or_else(|| {
                                parse_err(col, "closed, open, rank_deficient, uncertain or empty")
                            })?,
                    )
                };
                closure.push(verdict);
            }
        }
        Ok(table)
    }
}

/// `Some(i)` for a cable tension column name `t<i>` (i >= 1, no leading zero).
fn cable_number(name: &str) -> Option<usize> {
    let digits = name.strip_prefix('t')?;
    if digits.is_empty() || digits.starts_with('0') || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Passes the input through without comment lines (`#`) and blank lines,
/// remembering the line number where each CSV record starts.
///
/// The CSV parser's own line numbers do not count skipped lines; this keeps
/// the numbers in messages equal to the lines of the file.
struct LineFilter<R> {
    inner: R,
    buf: Vec<u8>,
    pos: usize,
    line: u64,
    in_quotes: bool,
    record_lines: Vec<u64>,
}

impl<R> LineFilter<R> {
    fn new(inner: R) -> Self {
        Self {
            inner,
            buf: Vec::new(),
            pos: 0,
            line: 0,
            in_quotes: false,
            record_lines: Vec::new(),
        }
    }

    /// Line number of record `record` (0 is the header); 0 when unknown.
    fn line_of(&self, record: u64) -> u64 {
        usize::try_from(record)
            .ok()
            .and_then(|r| self.record_lines.get(r).copied())
            .unwrap_or(0)
    }
}

impl<R: BufRead> Read for LineFilter<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        while self.pos >= self.buf.len() {
            self.buf.clear();
            self.pos = 0;
            if self.inner.read_until(b'\n', &mut self.buf)? == 0 {
                return Ok(0);
            }
            self.line += 1;
            if !self.in_quotes {
                let content = self.buf.trim_ascii_start();
                if content.is_empty() || content.starts_with(b"#") {
                    self.buf.clear();
                    continue;
                }
                self.record_lines.push(self.line);
            }
            if self.buf.iter().filter(|&&b| b == b'"').count() % 2 == 1 {
                self.in_quotes = !self.in_quotes;
            }
        }
        let n = out.len().min(self.buf.len() - self.pos);
        out[..n].copy_from_slice(&self.buf[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

fn csv_error<R>(name: &str, lines: &LineFilter<R>, e: csv::Error) -> Error {
    let line = e.position().map(|p| lines.line_of(p.record()));
    match e.into_kind() {
        csv::ErrorKind::Io(source) => Error::Io {
            action: "cannot read",
            path: name.to_string(),
            source,
        },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => Error::data(
            name,
            line,
            None,
            format!("the row has {len} fields"),
            format!("{expected_len}, as many as the header"),
        ),
        csv::ErrorKind::Utf8 { err, .. } => Error::data(
            name,
            line,
            None,
            format!(
                "malformed CSV: field {} is not valid UTF-8",
                err.field() + 1
            ),
            "UTF-8 text",
        ),
        other => Error::data(name, line, None, format!("malformed CSV: {other:?}"), ""),
    }
}
