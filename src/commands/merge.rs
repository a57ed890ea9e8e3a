//! `cdpr-wfw merge`: joins the parts of a sharded run into the CSV an unsharded run
//! writes, byte for byte, after checking that they fit together: one tool version and
//! config hash, every shard of 1..=N exactly once, contiguous rows.

use crate::error::{Error, Result};
use crate::export::meta::{read_meta, sidecar_path, RunMeta};
use crate::export::{check_distinct, Output, RunPath};
use std::io::{BufRead, BufReader, Write};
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
        return Err(Error::Usage("merge needs at least one part".into()));
    }
    let mut paths = vec![RunPath::output("-o", &opts.output)];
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
            Error::Usage(format!(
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
            return Err(Error::Usage(format!(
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
        return Err(Error::Usage(format!(
            "missing shard{}: {}",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        )));
    }
    let mut next = 0;
    for (p, m) in &parts {
        if m.rows[0] != next {
            return Err(Error::Usage(format!(
                "{} holds rows {}..{}, expected them to start at {next}",
                p.display(),
                m.rows[0],
                m.rows[1]
            )));
        }
        next = m.rows[1];
    }
    if next != first.grid_points {
        return Err(Error::Usage(format!(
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

/// Copies a part's data rows after checking its header and row count.
fn copy_rows(path: &Path, meta: &RunMeta, out: &mut Output) -> Result<u64> {
    let file = std::fs::File::open(path).map_err(|e| Error::io("cannot read", path, e))?;
    let mut lines = BufReader::new(file).lines();
    let header = lines
        .next()
        .transpose()
        .map_err(|e| Error::io("cannot read", path, e))?
        .unwrap_or_default();
    if header != meta.header {
        return Err(Error::Usage(format!(
            "{}: its header does not match its sidecar",
            path.display()
        )));
    }
    let mut n = 0u64;
    for line in lines {
        let line = line.map_err(|e| Error::io("cannot read", path, e))?;
        writeln!(out, "{line}")
            .map_err(|e| Error::io("cannot write output", Path::new(&out.name()), e))?;
        n += 1;
    }
    let expected = meta.rows[1] - meta.rows[0];
    if n != expected {
        return Err(Error::Usage(format!(
            "{} has {n} rows, its sidecar says {expected}: the part is incomplete or was edited",
            path.display()
        )));
    }
    Ok(n)
}
