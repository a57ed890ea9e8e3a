//! Reading measurement CSVs: robot samples (`x,y,z`, optional `roll,pitch,yaw`,
//! optional `time`, `l1..lN`, optional `f1..fN`) and DMA series (`time,force,elongation`).
//! Every problem names the file, the line and the column.

use crate::config::MAX_MAGNITUDE;
use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::path::Path;

/// One robot measurement.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Measured platform centre (m).
    pub position: Vector3<f64>,
    /// Measured roll, pitch, yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
    /// Time (s), if the file has it.
    pub time: Option<f64>,
    /// Measured cable lengths (m), config order.
    pub lengths: Vec<f64>,
    /// Measured tensions (N), if the file has them.
    pub tensions: Option<Vec<f64>>,
}

/// A robot measurement file.
#[derive(Debug, Clone)]
pub struct Measurements {
    /// The file, for messages.
    pub file: String,
    /// The samples in file order.
    pub samples: Vec<Sample>,
    /// Whether a `time` column was present.
    pub has_time: bool,
    /// Whether `f1..fN` were present.
    pub has_tensions: bool,
    /// What the reader noticed but accepted (a time step far below the others).
    pub warnings: Vec<String>,
}

pub(crate) fn bad(file: &str, line: u64, column: &str, msg: impl std::fmt::Display) -> Error {
    let column = (!column.is_empty()).then_some(column);
    Error::data(file, Some(line), column, msg.to_string(), "")
}

/// A CSV file read whole: its header and its data rows with their lines.
pub(crate) struct Table {
    pub(crate) file: String,
    pub(crate) header: Vec<String>,
    pub(crate) rows: Vec<(u64, csv::StringRecord)>,
}

/// Reads a CSV with a header (`#` comments, trimmed fields); no data rows is an error.
pub(crate) fn read_table(path: &Path) -> Result<Table> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("cannot read", path, e))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(&file, 1, "", e))?
        .iter()
        .map(|h| h.to_string())
        .collect();
    // NB: a repeated name would be read from its first column only, silently.
    for (i, h) in header.iter().enumerate() {
        if let Some(j) = header[..i].iter().position(|o| o == h) {
            return Err(bad(
                &file,
                1,
                h,
                format!(
                    "appears twice in the header (fields {} and {})",
                    j + 1,
                    i + 1
                ),
            ));
        }
    }
    // NB: the reader is not flexible: a row whose field count differs from the
    // header's is refused here, so the callers need not count fields.
    let mut rows = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            bad(&file, line, "", e)
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        rows.push((line, rec));
    }
    if rows.is_empty() {
        return Err(bad(&file, 1, "", "no data rows"));
    }
    Ok(Table { file, header, rows })
}

/// Most samples `fit` reads: its Jacobians hold every residual for every parameter
/// (about 10 ms of CPU and 5 kB per sample for 8 cables: 2000 samples take 19 s, 10^6
/// took 5.3 GB and printed nothing for minutes).
pub const MAX_FIT_SAMPLES: usize = 20_000;

impl Table {
    /// The columns `{prefix}1..{prefix}n`, one per cable; `None` if there is none
    /// (`required` false only). A gap or an extra one is named.
    fn numbered_columns(
        &self,
        prefix: &str,
        n: usize,
        why: &str,
        required: bool,
    ) -> Result<Option<Vec<usize>>> {
        let numbered: Vec<&String> = self
            .header
            .iter()
            .filter(|h| {
                h.len() > prefix.len()
                    && h.starts_with(prefix)
                    && h[prefix.len()..].chars().all(|c| c.is_ascii_digit())
            })
            .collect();
        if numbered.is_empty() && !required {
            return Ok(None);
        }
        let mut cols = Vec::with_capacity(n);
        for i in 1..=n {
            let name = format!("{prefix}{i}");
            match self.col(&name) {
                Some(c) => cols.push(c),
                None => {
                    return Err(bad(
                        &self.file,
                        1,
                        &name,
                        format!(
                            "missing ({why}; the config has {n} cables, so {prefix}1..{prefix}{n} are needed; the header has: {})",
                            self.header.join(",")
                        ),
                    ))
                }
            }
        }
        if let Some(extra) = numbered
            .iter()
            .find(|h| !cols.iter().any(|&c| &self.header[c] == **h))
        {
            return Err(bad(
                &self.file,
                1,
                extra,
                format!("the config has {n} cables, so only {prefix}1..{prefix}{n} are expected"),
            ));
        }
        Ok(Some(cols))
    }

    fn numbered(&self, prefix: &str, n: usize, why: &str) -> Result<Option<Vec<usize>>> {
        self.numbered_columns(prefix, n, why, prefix == "l")
    }

    pub(crate) fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    pub(crate) fn need(&self, name: &str, why: &str) -> Result<usize> {
        self.col(name).ok_or_else(|| {
            bad(
                &self.file,
                1,
                name,
                format!("missing ({why}; the header has: {})", self.header.join(",")),
            )
        })
    }

    pub(crate) fn value(&self, line: u64, rec: &csv::StringRecord, col: usize) -> Result<f64> {
        let name = &self.header[col];
        let s = rec.get(col).unwrap_or("");
        let v: f64 = s
            .parse()
            .map_err(|_| bad(&self.file, line, name, format!("\"{s}\" is not a number")))?;
        if !v.is_finite() {
            return Err(bad(&self.file, line, name, format!("{s} is not finite")));
        }
        // NB: capped as configs are (lengths x 1e300 gave RMS "-" and "no structure").
        if v.abs() > MAX_MAGNITUDE {
            return Err(bad(
                &self.file,
                line,
                name,
                format!("{s} is larger than {MAX_MAGNITUDE:e} in magnitude (SI units: m, rad, s, N are expected)"),
            ));
        }
        Ok(v)
    }
}

/// Reads a robot measurement CSV for a robot of `n_cables` cables. Lengths may be
/// negative (relative encoders).
pub fn read_measurements(path: &Path, n_cables: usize) -> Result<Measurements> {
    let t = read_table(path)?;
    refuse_own_output(&t)?;
    let cx = [
        t.need("x", "the measured platform centre")?,
        t.need("y", "the measured platform centre")?,
        t.need("z", "the measured platform centre")?,
    ];
    let rpy = [t.col("roll"), t.col("pitch"), t.col("yaw")];
    let time = t.col("time");
    if t.rows.len() > MAX_FIT_SAMPLES {
        return Err(bad(
            &t.file,
            1,
            "",
            format!(
                "{} samples is more than the limit of {MAX_FIT_SAMPLES} for fit (its Jacobians grow with the samples times the parameters); subsample the file, for example every 10th row with `awk 'NR == 1 || NR % 10 == 2' FILE`",
                t.rows.len()
            ),
        ));
    }
    let lc = t
        .numbered("l", n_cables, "a measured cable length")?
        .expect("numbered columns are required");
    let fc = t.numbered("f", n_cables, "a measured tension")?;
    let mut samples = Vec::with_capacity(t.rows.len());
    for (line, rec) in &t.rows {
        let line = *line;
        let position = Vector3::new(
            t.value(line, rec, cx[0])?,
            t.value(line, rec, cx[1])?,
            t.value(line, rec, cx[2])?,
        );
        let mut angles = [0.0; 3];
        for (k, c) in rpy.iter().enumerate() {
            if let Some(c) = c {
                angles[k] = t.value(line, rec, *c)?;
            }
        }
        let time = time.map(|c| t.value(line, rec, c)).transpose()?;
        let lengths = lc
            .iter()
            .map(|&c| t.value(line, rec, c))
            .collect::<Result<Vec<_>>>()?;
        // NB: readings <= 0 are kept: relative encoders read from an unknown zero,
        // which `fit` then fits (an `encoder_zero` per cable).
        let tensions = fc
            .as_ref()
            .map(|fc| {
                fc.iter()
                    .map(|&c| {
                        let f = t.value(line, rec, c)?;
                        if f < 0.0 {
                            return Err(bad(
                                &t.file,
                                line,
                                &t.header[c],
                                format!("{f} N is negative: a cable only pulls, so a measured tension is >= 0 (a sensor with an offset needs its zero removed first)"),
                            ));
                        }
                        Ok(f)
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .transpose()?;
        samples.push(Sample {
            position,
            rpy: angles,
            time,
            lengths,
            tensions,
        });
    }
    let warnings = match time {
        Some(c) => check_times(&t.file, &t.header[c], &t.rows, &samples)?,
        None => Vec::new(),
    };
    Ok(Measurements {
        file: t.file,
        samples,
        has_time: time.is_some(),
        has_tensions: fc.is_some(),
        warnings,
    })
}

/// A time step below this fraction of the median step is named in a warning: rates of
/// change over it are differences of noise (and such samples are skipped as neighbours
/// of the time differences, see [`MIN_NEIGHBOUR_STEP`]).
pub const SHORT_STEP: f64 = 1e-3;

/// Neighbours closer in time than this fraction of the median step are not used for the
/// rates of change of `time_lag`: a sample 1e-9 s after the previous one made the rate a
/// difference of noise over 1e-9 s (27.6 mm instead of 0.11 mm, silently).
pub const MIN_NEIGHBOUR_STEP: f64 = 0.01;

/// The median of the positive steps between successive times (`0` when none).
pub fn median_step(times: &[f64]) -> f64 {
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if steps.is_empty() {
        return 0.0;
    }
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// Refuses times that do not increase strictly in file order (as `dma` does) and warns
/// about steps far below the median.
fn check_times(
    file: &str,
    column: &str,
    rows: &[(u64, csv::StringRecord)],
    samples: &[Sample],
) -> Result<Vec<String>> {
    let times: Vec<f64> = samples.iter().map(|s| s.time.unwrap_or(0.0)).collect();
    for (k, w) in times.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(bad(
                file,
                rows[k + 1].0,
                column,
                format!(
                    "t = {} s is not after the previous sample's t = {} s (line {}): the samples must be in time order with times that increase strictly (a repeated row?)",
                    w[1], w[0], rows[k].0
                ),
            ));
        }
    }
    let median = median_step(&times);
    let short: Vec<usize> = times
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] - w[0] < SHORT_STEP * median)
        .map(|(k, _)| k + 1)
        .collect();
    let mut out = Vec::new();
    if let Some(&k) = short.first() {
        out.push(format!(
            "{file}: {} time step(s) below {SHORT_STEP} of the median step of {median:.3e} s, the first at line {} (t = {} s, {:.3e} s after the previous sample): a repeated row? Such a sample is not used as a neighbour for rates of change",
            short.len(),
            rows[k].0,
            times[k],
            times[k] - times[k - 1]
        ));
    }
    Ok(out)
}

/// Refuses a file this tool wrote that is not a measurement: a voxel map of `analyze`
/// (its lengths are the commanded ones, so a fit to it explains nothing) or a sweep.
fn refuse_own_output(t: &Table) -> Result<()> {
    let has = |c: &str| t.header.iter().any(|h| h == c);
    let what = if has("feasible") && has("status") {
        Some("a voxel map written by `analyze` (it has the columns feasible and status)")
    } else if has("feasible_fraction") {
        Some("a sweep written by `sweep` (it has the column feasible_fraction)")
    } else {
        None
    };
    match what {
        Some(what) => Err(bad(
            &t.file,
            1,
            "",
            format!("this is {what}, not measurements: its cable lengths l1..lN are the ones the model commands, so fitting the model to them can only agree with itself"),
        )),
        None => Ok(()),
    }
}

/// A DMA series.
#[derive(Debug, Clone)]
pub struct DmaSeries {
    /// The file, for messages.
    pub file: String,
    /// Time (s).
    pub time: Vec<f64>,
    /// Force (N).
    pub force: Vec<f64>,
    /// Elongation (m).
    pub elongation: Vec<f64>,
}

/// Reads a DMA series CSV (`time,force,elongation`).
pub fn read_dma_series(path: &Path) -> Result<DmaSeries> {
    let t = read_table(path)?;
    let c = [
        t.need("time", "time in s")?,
        t.need("force", "force in N")?,
        t.need("elongation", "elongation in m")?,
    ];
    let mut s = DmaSeries {
        file: t.file.clone(),
        time: vec![],
        force: vec![],
        elongation: vec![],
    };
    for (line, rec) in &t.rows {
        s.time.push(t.value(*line, rec, c[0])?);
        s.force.push(t.value(*line, rec, c[1])?);
        s.elongation.push(t.value(*line, rec, c[2])?);
    }
    if s.time.len() < 16 {
        return Err(bad(
            &t.file,
            1,
            "",
            format!("{} samples: at least 16 are needed", s.time.len()),
        ));
    }
    Ok(s)
}
