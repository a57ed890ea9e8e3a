//! Shards: the K-th of N disjoint, balanced, contiguous parts of a grid's point order,
//! so that any batch engine can split a grid and the parts concatenate to the whole.

use std::fmt;
use std::ops::Range;

/// Part `index` (1-based) of `count` parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// 1-based part number, `1 <= index <= count`.
    pub index: u64,
    /// Number of parts, `>= 1`.
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// Parses `K/N` (`1 <= K <= N`).
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("expected K/N with 1 <= K <= N, for example 2/8, got \"{s}\"");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The point indices of this part of a grid of `len` points: part sizes differ by
    /// at most one, and the parts in order cover `0..len` exactly once.
    pub fn range(&self, len: u64) -> Range<u64> {
        let at = |k: u64| ((k as u128 * len as u128) / self.count as u128) as u64;
        at(self.index - 1)..at(self.index)
    }
}

/// FNV-1a 64 over the bytes of a part's data rows as written (after the header line),
/// fed in pieces: what a part's sidecar records and `merge` checks, so that rows that
/// were edited, reordered or cut are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowsChecksum(u64);

impl Default for RowsChecksum {
    fn default() -> Self {
        RowsChecksum(0xcbf2_9ce4_8422_2325)
    }
}

impl RowsChecksum {
    /// Adds `bytes` to the checksum.
    pub fn update(&mut self, bytes: &[u8]) {
        self.0 = bytes.iter().fold(self.0, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
    }

    /// The checksum as 16 hex digits, as the sidecar stores it.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_cover_the_grid_once_and_are_balanced() {
        for len in [0u64, 1, 5, 343, 1000, 1001] {
            for count in [1u64, 2, 3, 7, 16] {
                let mut next = 0;
                let mut sizes = Vec::new();
                for index in 1..=count {
                    let r = Shard { index, count }.range(len);
                    assert_eq!(r.start, next, "len {len}, {index}/{count}");
                    next = r.end;
                    sizes.push(r.end - r.start);
                }
                assert_eq!(next, len);
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "{sizes:?}");
            }
        }
    }

    #[test]
    fn rows_checksum_is_fnv1a64_in_pieces() {
        let mut c = RowsChecksum::default();
        c.update(b"foo");
        c.update(b"");
        c.update(b"bar");
        assert_eq!(c.hex(), "85944171f73967e8");
        assert_eq!(
            c.hex(),
            format!("{:016x}", crate::export::meta::fnv1a64(b"foobar"))
        );
        let mut swapped = RowsChecksum::default();
        swapped.update(b"barfoo");
        assert_ne!(swapped, c, "the order of the rows counts");
    }

    #[test]
    fn parses_and_refuses() {
        assert_eq!("2/8".parse(), Ok(Shard { index: 2, count: 8 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(
            Shard {
                index: u64::MAX,
                count: u64::MAX
            }
            .range(u64::MAX)
            .end,
            u64::MAX
        );
    }
}
