//! Colours: the tension colour map (dark blue for low, through cyan, green and yellow,
//! to dark red for high, like the paper's figures), face shading and fixed colours.

use plotters::style::RGBColor;

/// The picture's background (white): what an infeasible voxel of a 3D view shows.
pub const BACKGROUND: RGBColor = RGBColor(255, 255, 255);

/// The colour of every drawn voxel when colouring by feasibility ([`Coloring::Feasible`](super::Coloring::Feasible)).
pub const FEASIBLE: RGBColor = RGBColor(70, 150, 90);

/// Text, axes and outlines.
pub const INK: RGBColor = RGBColor(30, 30, 30);

/// The robot frame's edges.
pub const FRAME: RGBColor = RGBColor(150, 150, 150);

/// The robot frame's edges behind the voxels.
pub const FRAME_BACK: RGBColor = RGBColor(195, 195, 195);

/// The floor grid of a 3D view.
pub const FLOOR: RGBColor = RGBColor(215, 215, 215);

/// The pulleys.
pub const PULLEY: RGBColor = RGBColor(200, 40, 40);

/// The cells of infeasible points in a slice.
pub const INFEASIBLE: RGBColor = RGBColor(200, 200, 200);

/// The cells of points that could not be evaluated (invalid pose, solver error).
pub const INVALID: RGBColor = RGBColor(120, 120, 120);

/// Light lines: the cells of a slice that hold no drawn voxel.
pub const GRID: RGBColor = RGBColor(225, 225, 225);

/// Samples of the colour map at 0, 1/11, ..., 10/11 (a rainbow map from blue to red).
const STOPS: [(u8, u8, u8); 11] = [
    (35, 50, 175),
    (40, 90, 225),
    (45, 135, 245),
    (40, 180, 235),
    (35, 210, 195),
    (70, 230, 140),
    (140, 240, 80),
    (200, 230, 50),
    (245, 195, 45),
    (250, 145, 40),
    (225, 85, 30),
];

/// Past the last sample the map darkens to this red at 1.
const TOP: (u8, u8, u8) = (150, 20, 15);

/// The colour of `t` in [0, 1] (clamped; NaN is 0): piecewise linear between samples.
pub fn colormap(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    // 12 samples: STOPS then TOP, spaced evenly over [0, 1].
    let n = STOPS.len(); // intervals: n
    let x = t * n as f64;
    let i = (x.floor() as usize).min(n - 1);
    let f = x - i as f64;
    let a = STOPS[i];
    let b = if i + 1 < n { STOPS[i + 1] } else { TOP };
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// `value` scaled to [0, 1] over `[lo, hi]` (0.5 when the range is a single value).
pub fn normalize(value: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        ((value - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// `c` darkened by `factor` in [0, 1] (1 leaves it as it is).
pub fn shade(c: RGBColor, factor: f64) -> RGBColor {
    let f = factor.clamp(0.0, 1.0);
    let s = |v: u8| (v as f64 * f).round() as u8;
    RGBColor(s(c.0), s(c.1), s(c.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_ends_and_clamps() {
        let lo = colormap(0.0);
        assert_eq!((lo.0, lo.1, lo.2), STOPS[0]);
        let hi = colormap(1.0);
        assert_eq!((hi.0, hi.1, hi.2), TOP);
        assert_eq!(colormap(-3.0), colormap(0.0));
        assert_eq!(colormap(7.0), colormap(1.0));
        assert_eq!(colormap(f64::NAN), colormap(0.0));
        assert_ne!(colormap(0.3), colormap(0.7));
    }

    #[test]
    fn normalize_and_shade() {
        assert_eq!(normalize(5.0, 0.0, 10.0), 0.5);
        assert_eq!(normalize(5.0, 5.0, 5.0), 0.5);
        assert_eq!(shade(RGBColor(200, 100, 50), 0.5), RGBColor(100, 50, 25));
    }
}
