//! Reading a trajectory CSV: `time,x,y,z`, optional `roll,pitch,yaw` and the optional
//! derivative groups `vx,vy,vz`, `ax,ay,az`, `wx,wy,wz`, `alphax,alphay,alphaz`. Every
//! problem names the file, the line and the column.

use crate::error::{Error, Result};
use crate::fit::measurements::{bad, read_table};
use std::path::Path;

/// The column groups of a trajectory file, in the order of their names in messages.
pub const GROUPS: [(&str, [&str; 3]); 6] = [
    ("position", ["x", "y", "z"]),
    ("orientation", ["roll", "pitch", "yaw"]),
    ("velocity", ["vx", "vy", "vz"]),
    ("acceleration", ["ax", "ay", "az"]),
    ("angular velocity", ["wx", "wy", "wz"]),
    ("angular acceleration", ["alphax", "alphay", "alphaz"]),
];

/// Most samples a trajectory file may have (the output holds 3 N + 11 numbers each).
pub const MAX_SAMPLES: usize = 1_000_000;

/// The samples of a trajectory file as read: each group is `None` where the file does
/// not have it.
#[derive(Debug, Clone)]
pub struct RawPath {
    /// The file, for messages.
    pub file: String,
    /// The 1-based line of every sample.
    pub lines: Vec<u64>,
    /// Time of every sample (s), strictly increasing.
    pub time: Vec<f64>,
    /// Per group of [`GROUPS`], the three columns' values per sample, when given.
    pub groups: [Option<Vec<[f64; 3]>>; 6],
}

/// Reads a trajectory CSV.
pub fn read_path(path: &Path) -> Result<RawPath> {
    let t = read_table(path)?;
    let known: Vec<&str> = std::iter::once("time")
        .chain(GROUPS.iter().flat_map(|(_, c)| c.iter().copied()))
        .collect();
    if let Some(h) = t.header.iter().find(|h| !known.contains(&h.as_str())) {
        return Err(bad(
            &t.file,
            1,
            h,
            "not a trajectory column: expected time,x,y,z and optionally the groups roll,pitch,yaw (rad), vx,vy,vz (m/s), ax,ay,az (m/s^2), wx,wy,wz (rad/s, world frame), alphax,alphay,alphaz (rad/s^2)",
        ));
    }
    if t.rows.len() > MAX_SAMPLES {
        return Err(bad(
            &t.file,
            1,
            "",
            format!(
                "{} samples is more than the limit of {MAX_SAMPLES}: split the file",
                t.rows.len()
            ),
        ));
    }
    let time_col = t.need("time", "the sample time in s")?;
    let mut cols: [Option<[usize; 3]>; 6] = [None; 6];
    for (g, (name, names)) in GROUPS.iter().enumerate() {
        let found: Vec<Option<usize>> = names.iter().map(|c| t.col(c)).collect();
        let present = found.iter().filter(|c| c.is_some()).count();
        if present == 0 && g > 0 {
            continue;
        }
        if present < 3 {
            let missing = names
                .iter()
                .zip(&found)
                .find(|(_, c)| c.is_none())
                .map(|(n, _)| *n)
                .unwrap_or_default();
            return Err(bad(
                &t.file,
                1,
                missing,
                format!(
                    "missing: the {name} takes the three columns {} together (the header has: {})",
                    names.join(","),
                    t.header.join(",")
                ),
            ));
        }
        cols[g] = Some([
            found[0].unwrap_or(0),
            found[1].unwrap_or(0),
            found[2].unwrap_or(0),
        ]);
    }
    let mut out = RawPath {
        file: t.file.clone(),
        lines: Vec::with_capacity(t.rows.len()),
        time: Vec::with_capacity(t.rows.len()),
        groups: Default::default(),
    };
    for (g, c) in cols.iter().enumerate() {
        if c.is_some() {
            out.groups[g] = Some(Vec::with_capacity(t.rows.len()));
        }
    }
    for (line, rec) in &t.rows {
        let line = *line;
        let time = t.value(line, rec, time_col)?;
        if let Some(&last) = out.time.last() {
            // NB: `value` has rejected every non-finite number.
            if time <= last {
                return Err(bad(
                    &t.file,
                    line,
                    "time",
                    format!("{time} does not follow {last}: times must be strictly increasing"),
                ));
            }
        }
        for (g, c) in cols.iter().enumerate() {
            if let Some(c) = c {
                let v = [
                    t.value(line, rec, c[0])?,
                    t.value(line, rec, c[1])?,
                    t.value(line, rec, c[2])?,
                ];
                if let Some(k) = v
                    .iter()
                    .position(|x| x.abs() > crate::config::MAX_MAGNITUDE)
                {
                    return Err(bad(
                        &t.file,
                        line,
                        GROUPS[g].1[k],
                        format!(
                            "{} is beyond the magnitude of {:e} the tool accepts",
                            v[k],
                            crate::config::MAX_MAGNITUDE
                        ),
                    ));
                }
                if let Some(vals) = out.groups[g].as_mut() {
                    vals.push(v);
                }
            }
        }
        // NB: a spline through angles that wrap (179 deg, then -179 deg) would turn
        // the platform the long way round at a great speed; say so instead.
        if let (Some(prev), Some(angles)) = (out.lines.last(), out.groups[1].as_ref()) {
            let k = angles.len() - 1;
            for (a, (now, before)) in angles[k].iter().zip(&angles[k - 1]).enumerate() {
                if (now - before).abs() > std::f64::consts::PI {
                    return Err(bad(
                        &t.file,
                        line,
                        GROUPS[1].1[a],
                        format!(
                            "{} after {} on line {prev}: a step of more than pi rad between neighbouring samples (wrapped angles?)",
                            now, before
                        ),
                    ));
                }
            }
        }
        out.lines.push(line);
        out.time.push(time);
    }
    Ok(out)
}

/// An error of the trajectory file `file` at `line`, in `column`.
pub(crate) fn path_error(
    file: &str,
    line: u64,
    column: &str,
    msg: impl std::fmt::Display,
) -> Error {
    bad(file, line, column, msg)
}
