//! The checked reader of the voxel-map CSV, for every command that reads one
//! (`compare`, `plot`, `export`): the same checks (header, field counts, numbers,
//! status, duplicate positions) and the same messages, naming file, line and column.

use super::{parse_status, PointStatus};
use std::collections::{HashMap, HashSet};
use std::io::{self, BufRead, BufReader, Read};
use thiserror::Error;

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

/// Coordinates are matched after rounding to this many units per metre (1 nm).
const POSITION_SCALE: f64 = 1e9;

/// Largest coordinate magnitude in metres that can be keyed in nanometres.
const MAX_COORDINATE: f64 = 9.0e9;

/// A grid position (x, y, z) in metres, as parsed from the file.
pub type Position = [f64; 3];

/// A voxel map that cannot be used: unreadable, malformed, or (for a comparison) not
/// matching the other map or the options (exit code 2).
#[derive(Debug, Error)]
pub enum MapError {
    /// A file could not be opened or read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// The file is empty: there is no header line.
    #[error("{file}: no header line: expected a CSV header starting x,y,z,feasible,status,max_tension,worst_case,t1,...")]
    NoHeader {
        /// The file.
        file: String,
    },
    /// A required column is absent from the header.
    #[error("{file}, line {line}: the header has no column `{column}`: expected x,y,z,feasible,status,max_tension,worst_case and t1..tN")]
    MissingColumn {
        /// The file.
        file: String,
        /// Line number of the header.
        line: u64,
        /// The missing column.
        column: String,
    },
    /// A column name appears twice in the header.
    #[error("{file}, line {line}: column `{column}` appears twice in the header: expected each column once")]
    DuplicateColumn {
        /// The file.
        file: String,
        /// Line number of the header.
        line: u64,
        /// The repeated column.
        column: String,
    },
    /// The two files describe robots with different numbers of cables.
    #[error("cable counts differ: {ref_file} has {ref_cables} cables (t1..t{ref_cables}), {new_file} has {new_cables} (t1..t{new_cables}): expected the same robot in both files")]
    CableCountMismatch {
        /// The reference file.
        ref_file: String,
        /// Cable count of the reference file.
        ref_cables: usize,
        /// The new file.
        new_file: String,
        /// Cable count of the new file.
        new_cables: usize,
    },
    /// A row has a different number of fields than the header.
    #[error("{file}, line {line}: the row has {found} fields: expected {expected}, as many as the header")]
    FieldCount {
        /// The file.
        file: String,
        /// Line number of the row.
        line: u64,
        /// Number of fields in the header.
        expected: u64,
        /// Number of fields in the row.
        found: u64,
    },
    /// A field could not be parsed.
    #[error("{file}, line {line}, column `{column}`: cannot parse {value:?}: expected {expected}")]
    Parse {
        /// The file.
        file: String,
        /// Line number of the row.
        line: u64,
        /// The column.
        column: String,
        /// The field as written.
        value: String,
        /// What the field should have been.
        expected: &'static str,
    },
    /// A number is NaN or infinite.
    #[error("{file}, line {line}, column `{column}`: value {value:?} is not finite: expected a finite number")]
    NonFinite {
        /// The file.
        file: String,
        /// Line number of the row.
        line: u64,
        /// The column.
        column: String,
        /// The field as written.
        value: String,
    },
    /// The fields of a row contradict each other.
    #[error("{file}, line {line}, column `{column}`: {message}")]
    Inconsistent {
        /// The file.
        file: String,
        /// Line number of the row.
        line: u64,
        /// The column found wrong.
        column: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The same position appears twice in one file.
    #[error("{file}, line {line}, columns x,y,z: position ({x}, {y}, {z}) already appears on line {first_line}: expected each position once")]
    DuplicatePosition {
        /// The file.
        file: String,
        /// Line number of the second occurrence.
        line: u64,
        /// Line number of the first occurrence.
        first_line: u64,
        /// x of the position in metres.
        x: f64,
        /// y of the position in metres.
        y: f64,
        /// z of the position in metres.
        z: f64,
    },
    /// The file is not well-formed CSV (for example invalid UTF-8).
    #[error("{file}, line {line}: malformed CSV: {message}")]
    Csv {
        /// The file.
        file: String,
        /// Line number, 0 when unknown.
        line: u64,
        /// The parser's message.
        message: String,
    },
    /// A tolerance is negative, NaN or infinite.
    #[error("option --{name}: {value} is not allowed: expected a finite number >= 0")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// The value given.
        value: f64,
    },
}

impl MapError {
    /// Process exit code for unusable input: always 2.
    pub fn exit_code(&self) -> i32 {
        2
    }
}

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
}

impl Table {
    pub(crate) fn stride(&self) -> usize {
        self.value_names.len()
    }

    pub(crate) fn value(&self, row: usize, col: usize) -> f64 {
        self.values[row * self.stride() + col]
    }

    /// Reads and checks a voxel map; `name` is used in messages.
    pub(crate) fn read(name: &str, input: impl Read) -> Result<Table, MapError> {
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
            return Err(MapError::NoHeader {
                file: name.to_string(),
            });
        }
        let header_line = rdr.get_ref().line_of(0);
        let header: Vec<String> = headers.iter().map(str::to_string).collect();

        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (i, h) in header.iter().enumerate() {
            if by_name.insert(h.as_str(), i).is_some() {
                return Err(MapError::DuplicateColumn {
                    file: name.to_string(),
                    line: header_line,
                    column: h.clone(),
                });
            }
        }
        let missing = |column: String| MapError::MissingColumn {
            file: name.to_string(),
            line: header_line,
            column,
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
        };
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
            let parse_err = |col: usize, expected: &'static str| MapError::Parse {
                file: name.to_string(),
                line,
                column: header[col].clone(),
                value: field(col).to_string(),
                expected,
            };
            let finite = |col: usize, expected: &'static str| -> Result<f64, MapError> {
                let v: f64 = field(col).parse().map_err(|_| parse_err(col, expected))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(MapError::NonFinite {
                        file: name.to_string(),
                        line,
                        column: header[col].clone(),
                        value: field(col).to_string(),
                    })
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
                return Err(MapError::Inconsistent {
                    file: name.to_string(),
                    line,
                    column: header[istatus].clone(),
                    message: format!(
                        "status `{}` contradicts feasible = {feasible}: expected status `feasible` exactly when feasible is true",
                        status.name()
                    ),
                });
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
                return Err(MapError::DuplicatePosition {
                    file: name.to_string(),
                    line,
                    first_line: table.lines[first],
                    x: pos[0],
                    y: pos[1],
                    z: pos[2],
                });
            }
            table.index.insert(key, row);
            table.keys.push(key);
            table.positions.push(pos);
            table.status.push(status);
            table.worst_case.push(id);
            table.lines.push(line);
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

fn csv_error<R>(name: &str, lines: &LineFilter<R>, e: csv::Error) -> MapError {
    let line = e.position().map_or(0, |p| lines.line_of(p.record()));
    let file = name.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(source) => MapError::Io { file, source },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => MapError::FieldCount {
            file,
            line,
            expected: expected_len,
            found: len,
        },
        csv::ErrorKind::Utf8 { err, .. } => MapError::Csv {
            file,
            line,
            message: format!(
                "field {} is not valid UTF-8: expected UTF-8 text",
                err.field() + 1
            ),
        },
        other => MapError::Csv {
            file,
            line,
            message: format!("{other:?}"),
        },
    }
}
