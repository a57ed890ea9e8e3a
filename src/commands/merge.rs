//! `cdpr-wfw merge`: joins the parts of a sharded run into the CSV an unsharded run
//! writes, byte for byte, after checking that they fit together: one tool version and
//! config hash, every shard of 1..=N exactly once, contiguous rows, and in each part the
//! record count and rows checksum its sidecar gives.

use crate::error::{Error, Result};
use crate::export::meta::{read_meta, sidecar_path, RunMeta};
use crate::export::{check_distinct, Output, RunPath};
use crate::workspace::RowsChecksum;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};

/// Options of `merge`.
#[derive(Debug, Clone)]
pub struct MergeOptions {
    /// The parts, in any order.
    pub parts: Vec<PathBuf>,
    /// The merged CSV.
    pub output: PathBuf,
}

/// Merges the parts; returns the number of rows written.
pub fn merge(opts: &MergeOptions) -> Result<u64> {
    if opts.parts.is_empty() {
        return Err(Error::Unmet("merge needs at least one part".into()));
    }
    let mut paths = vec![RunPath::output("output", &opts.output)];
    for p in &opts.parts {
        paths.push(RunPath::input("PART", p));
        paths.push(RunPath::input(
            format!("the sidecar of PART {}:", p.display()),
            &sidecar_path(p),
        ));
    }
    check_distinct(&paths)?;
    let mut parts: Vec<(PathBuf, RunMeta)> = Vec::with_capacity(opts.parts.len());
    for p in &opts.parts {
        parts.push((p.clone(), read_meta(p)?));
    }
    let (first_path, first) = (&parts[0].0.clone(), parts[0].1.clone());
    for (p, m) in &parts[1..] {
        let foreign = |what: &str, a: &str, b: &str| {
            Error::Mismatch(format!(
                "{} is a foreign shard: its {what} is {a}, {} has {b}",
                p.display(),
                first_path.display()
            ))
        };
        if m.tool != first.tool || m.version != first.version {
            return Err(foreign(
                "tool version",
                &format!("{} {}", m.tool, m.version),
                &format!("{} {}", first.tool, first.version),
            ));
        }
        if m.config_hash != first.config_hash {
            return Err(foreign("config hash", &m.config_hash, &first.config_hash));
        }
        if m.shard.count != first.shard.count {
            return Err(foreign(
                "shard count",
                &m.shard.count.to_string(),
                &first.shard.count.to_string(),
            ));
        }
        if m.header != first.header || m.grid_points != first.grid_points {
            return Err(foreign(
                "header or grid",
                &m.grid_points.to_string(),
                &first.grid_points.to_string(),
            ));
        }
    }
    parts.sort_by_key(|(_, m)| m.shard.index);
    for w in parts.windows(2) {
        if w[0].1.shard.index == w[1].1.shard.index {
            return Err(Error::Mismatch(format!(
                "shard {} is given twice: {} and {}",
                w[0].1.shard,
                w[0].0.display(),
                w[1].0.display()
            )));
        }
    }
    let count = first.shard.count;
    let have: Vec<u64> = parts.iter().map(|(_, m)| m.shard.index).collect();
    let missing: Vec<String> = (1..=count)
        .filter(|k| !have.contains(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Mismatch(format!(
            "missing shard{}: {}",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        )));
    }
    let mut next = 0;
    for (p, m) in &parts {
        if m.rows[0] != next {
            return Err(Error::Mismatch(format!(
                "{} holds rows {}..{}, expected them to start at {next}",
                p.display(),
                m.rows[0],
                m.rows[1]
            )));
        }
        next = m.rows[1];
    }
    if next != first.grid_points {
        return Err(Error::Mismatch(format!(
            "the parts end at row {next} of {}",
            first.grid_points
        )));
    }

    let mut out = Output::create(&opts.output)?;
    let out_path = opts.output.clone();
    let werr = |e| Error::io("cannot write output", &out_path, e);
    writeln!(out, "{}", first.header).map_err(werr)?;
    let mut rows = 0u64;
    for (p, m) in &parts {
        rows += copy_rows(p, m, &mut out)?;
    }
    out.commit()?;
    Ok(rows)
}

/// Copies a part's data rows after checking its header, its record count (CSV records,
/// read by the csv reader: a quoted field may hold a newline) and the checksum of its
/// rows against its sidecar. The bytes are copied as they are.
fn copy_rows(path: &Path, meta: &RunMeta, out: &mut Output) -> Result<u64> {
    let rerr = |e| Error::io("cannot read", path, e);
    let file = std::fs::File::open(path).map_err(rerr)?;
    let mut reader = BufReader::new(file);
    let mut header = Vec::new();
    reader.read_until(b'\n', &mut header).map_err(rerr)?;
    let header = String::from_utf8_lossy(&header);
    if header.trim_end_matches(['\n', '\r']) != meta.header {
        return Err(Error::data(
            path.display().to_string(),
            None,
            None,
            "its header does not match its sidecar",
            "",
        ));
    }
    let mut tee = Tee {
        inner: reader,
        out,
        checksum: RowsChecksum::default(),
        write_error: None,
    };
    let mut records = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(&mut tee);
    let mut record = csv::ByteRecord::new();
    let mut n = 0u64;
    loop {
        match records.read_byte_record(&mut record) {
            Ok(true) => n += 1,
            Ok(false) => break,
            Err(e) => {
                if let Some(e) = tee.write_error.take() {
                    return Err(Error::io(
                        "cannot write output",
                        Path::new(&tee.out.name()),
                        e,
                    ));
                }
                return Err(Error::data(
                    path.display().to_string(),
                    None,
                    None,
                    format!("not a valid voxel map: {e}"),
                    "",
                ));
            }
        }
    }
    drop(records);
    if let Some(e) = tee.write_error.take() {
        return Err(Error::io(
            "cannot write output",
            Path::new(&tee.out.name()),
            e,
        ));
    }
    let expected = meta.rows[1] - meta.rows[0];
    if n != expected {
        return Err(Error::data(
            path.display().to_string(),
            None,
            None,
            format!("{n} rows, its sidecar says {expected}: the part is incomplete or was edited"),
            "",
        ));
    }
    let checksum = tee.checksum.hex();
    if checksum != meta.rows_checksum {
        return Err(Error::data(
            path.display().to_string(),
            None,
            None,
            format!(
                "the checksum of its rows is {checksum}, its sidecar says {}: the rows were edited or reordered",
                meta.rows_checksum
            ),
            "",
        ));
    }
    Ok(n)
}

/// Passes what it reads to the merged output and the checksum.
struct Tee<'a, R> {
    inner: R,
    out: &'a mut Output,
    checksum: RowsChecksum,
    /// The first failed write; reading stops with it.
    write_error: Option<std::io::Error>,
}

impl<R: Read> Read for Tee<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.checksum.update(&buf[..n]);
        if let Err(e) = self.out.write_all(&buf[..n]) {
            let kind = e.kind();
            self.write_error = Some(e);
            return Err(std::io::Error::new(kind, "cannot write output"));
        }
        Ok(n)
    }
}
