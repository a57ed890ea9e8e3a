//! The voxel-map CSV: one row per grid point in grid order. Columns:
//! `x,y,z,feasible,status,max_tension,worst_case,t1..tN,min_tension,failed_case,cause,detail`.
//! Numbers are plain decimals that round-trip (Rust's shortest representation);
//! fields that do not apply are empty, never NaN. With the cable columns (an elastic
//! tension model) `l1..lN` (commanded lengths, m), `dl1..dlN` (elongations, m),
//! `k1..kN` (axial stiffness, N/m) under the worst case's tensions, then `k_min` (the
//! smallest eigenvalue of the platform stiffness) and its direction
//! `k_min_x,k_min_y,k_min_z,k_min_rx,k_min_ry,k_min_rz` follow.

use crate::config::Config;
use crate::workspace::{PointRecord, PointStatus};
use std::fmt::Write as _;
use std::io::{self, Write};

/// Which optional column groups a CSV has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Columns {
    /// The cable-model columns (`l`, `dl`, `k`, `k_min` and its direction).
    pub cable: bool,
}

/// The header line (with newline) for `n` cables.
pub fn header(n: usize, columns: Columns) -> String {
    let mut h = String::from("x,y,z,feasible,status,max_tension,worst_case");
    for i in 1..=n {
        let _ = write!(h, ",t{i}");
    }
    h.push_str(",min_tension,failed_case,cause,detail");
    if columns.cable {
        for prefix in ["l", "dl", "k"] {
            for i in 1..=n {
                let _ = write!(h, ",{prefix}{i}");
            }
        }
        h.push_str(",k_min,k_min_x,k_min_y,k_min_z,k_min_rx,k_min_ry,k_min_rz");
    }
    h.push('\n');
    h
}

/// Appends `v` as a plain decimal; `-0` is written `0`.
pub fn push_number(buf: &mut String, v: f64) {
    debug_assert!(v.is_finite());
    let v = if v == 0.0 { 0.0 } else { v };
    let _ = write!(buf, "{v}");
}

/// Appends a text field, quoted when it holds a comma, a quote or a line break.
pub fn push_text(buf: &mut String, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        buf.push('"');
        buf.push_str(&s.replace('"', "\"\""));
        buf.push('"');
    } else {
        buf.push_str(s);
    }
}

/// Formats one record as a CSV line (with newline) into `buf` (cleared first).
pub fn format_record(buf: &mut String, rec: &PointRecord, config: &Config, columns: Columns) {
    buf.clear();
    for v in rec.position {
        push_number(buf, v);
        buf.push(',');
    }
    let feasible = rec.status == PointStatus::Feasible;
    buf.push_str(if feasible { "true," } else { "false," });
    buf.push_str(rec.status.name());
    buf.push(',');
    if feasible {
        push_number(buf, rec.max_tension);
        buf.push(',');
        push_text(buf, &config.load_cases[rec.worst_case].name);
    } else {
        buf.push(',');
    }
    for i in 0..config.cable_count() {
        buf.push(',');
        if feasible {
            push_number(buf, rec.tensions[i]);
        }
    }
    buf.push(',');
    if feasible {
        push_number(buf, rec.min_tension);
    }
    buf.push(',');
    if let Some(c) = rec.failed_case {
        push_text(buf, &config.load_cases[c].name);
    }
    buf.push(',');
    if let Some(c) = rec.cause {
        buf.push_str(c.name());
    }
    buf.push(',');
    push_text(buf, &rec.detail);
    if columns.cable {
        let n = config.cable_count();
        match &rec.cable {
            Some(c) => {
                for v in c
                    .unstretched
                    .iter()
                    .chain(&c.elongation)
                    .chain(&c.axial_stiffness)
                {
                    buf.push(',');
                    push_number(buf, *v);
                }
                buf.push(',');
                push_number(buf, c.k_min);
                for v in c.k_min_direction {
                    buf.push(',');
                    push_number(buf, v);
                }
            }
            None => buf.push_str(&",".repeat(3 * n + 7)),
        }
    }
    buf.push('\n');
}

/// Writes records as CSV lines.
pub struct CsvWriter {
    buf: String,
    columns: Columns,
}

impl CsvWriter {
    /// A writer of the given column groups.
    pub fn new(columns: Columns) -> Self {
        CsvWriter {
            buf: String::with_capacity(512),
            columns,
        }
    }

    /// Writes `records` to `out`.
    pub fn write(
        &mut self,
        out: &mut impl Write,
        records: &[PointRecord],
        config: &Config,
    ) -> io::Result<()> {
        for rec in records {
            format_record(&mut self.buf, rec, config, self.columns);
            out.write_all(self.buf.as_bytes())?;
        }
        Ok(())
    }

    /// The CSV lines of `records`, as one string (for formatting blocks in parallel).
    pub fn format_block(&self, records: &[PointRecord], config: &Config) -> String {
        let mut block = String::with_capacity(records.len() * 200);
        let mut line = String::new();
        for rec in records {
            format_record(&mut line, rec, config, self.columns);
            block.push_str(&line);
        }
        block
    }
}
