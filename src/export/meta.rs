//! The sidecar of a sharded voxel map (`OUT.csv.meta.json`): which tool and version made
//! it, from which effective config (a hash), which shard and rows, under which header,
//! so that `merge` can check that parts fit together.

use crate::error::{Error, Result};
use crate::workspace::Shard;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a sharded run records beside its CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMeta {
    /// Always `cdpr-wfw`.
    pub tool: String,
    /// The tool version.
    pub version: String,
    /// FNV-1a 64 hash (hex) of the effective config and the options that change rows.
    pub config_hash: String,
    /// Points of the whole grid.
    pub grid_points: u64,
    /// The shard.
    pub shard: Shard,
    /// The point indices `[start, end)` of this part.
    pub rows: [u64; 2],
    /// The CSV header line, without newline.
    pub header: String,
    /// FNV-1a 64 (hex) of the bytes after the header line: the data rows as written.
    pub rows_checksum: String,
}

/// The sidecar path of a CSV: `OUT.csv` -> `OUT.csv.meta.json`.
pub fn sidecar_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".meta.json");
    PathBuf::from(s)
}

/// FNV-1a, 64 bit: a hash that is the same on every platform and version.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Reads a part's sidecar.
pub fn read_meta(csv: &Path) -> Result<RunMeta> {
    let path = sidecar_path(csv);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::data(
            csv.display().to_string(),
            None,
            None,
            format!("cannot read its sidecar {} ({e})", path.display()),
            "the parts of a sharded analysis, each with its sidecar",
        )
    })?;
    serde_json::from_str(&text).map_err(|e| {
        Error::data(
            path.display().to_string(),
            None,
            None,
            format!("not a valid sidecar: {e}"),
            "",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn sidecar_sits_beside_the_csv() {
        assert_eq!(
            sidecar_path(Path::new("out/a.csv")),
            PathBuf::from("out/a.csv.meta.json")
        );
    }
}
