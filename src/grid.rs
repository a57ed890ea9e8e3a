//! The analysis grid, built from integer counts so that every point is `lo + k*step`
//! exactly once and the order is fixed: x fastest, then y, then z (docs/model.md 8).

/// Grids larger than this are refused: at any plausible speed they would not finish.
pub const MAX_GRID_POINTS: u64 = 10_000_000_000;

/// Grid coordinates are rounded to this resolution (m), so that `-0.3 + 1*0.1` is
/// computed and written as `-0.2`, not `-0.19999999999999998`.
pub const COORDINATE_RESOLUTION: f64 = 1e-9;

/// A Cartesian grid of inclusive ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Lower bound per axis (m).
    pub lo: [f64; 3],
    /// Step per axis (m).
    pub step: [f64; 3],
    /// Points per axis: `round((hi - lo)/step) + 1`.
    pub counts: [u64; 3],
}

impl Grid {
    /// A grid over `ranges` (`[lo, hi]` per axis, `lo <= hi`, finite) with `steps` (> 0).
    /// Returns the grid and warnings (an axis whose range is not a whole number of
    /// steps: its last point is `lo + round((hi-lo)/step)*step`, not `hi`).
    pub fn new(ranges: [[f64; 2]; 3], steps: [f64; 3]) -> Result<(Grid, Vec<String>), String> {
        let mut counts = [0u64; 3];
        let mut warnings = Vec::new();
        for axis in 0..3 {
            let [lo, hi] = ranges[axis];
            let q = (hi - lo) / steps[axis];
            if !q.is_finite() || q > 1e12 {
                return Err(format!(
                    "axis {} has {q:e} steps of {} m: far too many points",
                    ["x", "y", "z"][axis],
                    steps[axis]
                ));
            }
            let k = q.round();
            if (q - k).abs() > 1e-6 {
                warnings.push(format!(
                    "grid.{}: [{lo}, {hi}] is not a whole number of steps of {}; the last point is {}",
                    ["x", "y", "z"][axis],
                    steps[axis],
                    snap(lo + k * steps[axis])
                ));
            }
            counts[axis] = k as u64 + 1;
        }
        Ok((
            Grid {
                lo: [ranges[0][0], ranges[1][0], ranges[2][0]],
                step: steps,
                counts,
            },
            warnings,
        ))
    }

    /// Number of points (saturating; always checked against [`MAX_GRID_POINTS`]).
    pub fn len(&self) -> u64 {
        self.counts.iter().fold(1u64, |a, &c| a.saturating_mul(c))
    }

    /// True if the grid has no points (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Coordinate `k` along `axis`, rounded to [`COORDINATE_RESOLUTION`].
    pub fn coordinate(&self, axis: usize, k: u64) -> f64 {
        snap(self.lo[axis] + k as f64 * self.step[axis])
    }

    /// The point of linear index `index` (x fastest, then y, then z).
    pub fn point(&self, index: u64) -> [f64; 3] {
        let [nx, ny, _] = self.counts;
        let (i, rest) = (index % nx, index / nx);
        let (j, k) = (rest % ny, rest / ny);
        [
            self.coordinate(0, i),
            self.coordinate(1, j),
            self.coordinate(2, k),
        ]
    }
}

/// Rounds to [`COORDINATE_RESOLUTION`] and removes negative zero.
pub fn snap(v: f64) -> f64 {
    // NB: dividing the rounded count by the exact power of ten gives the double nearest
    // the decimal, which prints as that decimal.
    let s = (v * 1e9).round() / 1e9;
    if s == 0.0 {
        0.0
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_has_343_points_in_order() {
        let (g, w) = Grid::new([[-0.3, 0.3], [-0.3, 0.3], [0.1, 0.7]], [0.1; 3]).unwrap();
        assert!(w.is_empty());
        assert_eq!(g.counts, [7, 7, 7]);
        assert_eq!(g.len(), 343);
        assert_eq!(g.point(0), [-0.3, -0.3, 0.1]);
        assert_eq!(g.point(1), [-0.2, -0.3, 0.1]);
        assert_eq!(g.point(7), [-0.3, -0.2, 0.1]);
        assert_eq!(g.point(49), [-0.3, -0.3, 0.2]);
        assert_eq!(g.point(342), [0.3, 0.3, 0.7]);
        // Every coordinate prints as the short decimal.
        for i in 0..7 {
            let x = g.coordinate(0, i);
            assert!(format!("{x}").len() <= 4, "{x}");
        }
    }

    #[test]
    fn uneven_range_warns_and_rounds() {
        let (g, w) = Grid::new([[0.0, 1.0], [0.0, 0.0], [0.0, 0.0]], [0.3, 1.0, 1.0]).unwrap();
        assert_eq!(g.counts, [4, 1, 1]);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("grid.x"), "{}", w[0]);
        assert_eq!(g.point(3), [0.9, 0.0, 0.0]);
    }

    #[test]
    fn absurd_grid_is_counted_without_overflow() {
        let (g, _) = Grid::new([[0.0, 1.0]; 3], [1e-5; 3]).unwrap();
        assert_eq!(g.len(), 100_001u64.pow(3));
        assert!(g.len() > MAX_GRID_POINTS);
        assert!(Grid::new([[0.0, 1.0]; 3], [1e-300; 3]).is_err());
    }
}
