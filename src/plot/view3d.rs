//! A 3D view: an orthographic projection of the drawn voxels as shaded cubes. Faces
//! turned away from the viewer and faces shared by two drawn voxels are skipped; the
//! rest are painted from the farthest voxel to the nearest (painter's algorithm, exact
//! for equal cubes on a grid). The frame's edges and pulleys are drawn when known.

use super::color::{shade, FRAME, INK, PULLEY};
use super::{draw_err, font, Frame, PlotInfo, PlotSpec, Rect, Section, View, VoxelMap, TEXT_FONT};
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::HashSet;

/// Shading of a face by its outward normal: axis (0, 1, 2) and side (-1 or +1).
/// The top is lit fully, the bottom least.
pub fn face_shade(axis: usize, side: i32) -> f64 {
    match (axis, side > 0) {
        (2, true) => 1.0,
        (2, false) => 0.5,
        (0, _) => 0.82,
        _ => 0.66,
    }
}

/// Voxels projected smaller than this (px) get no outlines.
const OUTLINE_MIN_PX: f64 = 9.0;

/// An orthographic camera: screen axes `right`, `up` and the direction `to_viewer`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Camera {
    to_viewer: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    scale: f64,
    offset: (f64, f64),
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Camera {
    fn new(view: View) -> Camera {
        let (az, el) = view.angles();
        let (az, el) = (az.to_radians(), el.to_radians());
        let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        // right = forward x z with forward = -d; up = right x forward.
        let right = [-az.sin(), az.cos(), 0.0];
        let f = [-d[0], -d[1], -d[2]];
        let up = [
            right[1] * f[2] - right[2] * f[1],
            right[2] * f[0] - right[0] * f[2],
            right[0] * f[1] - right[1] * f[0],
        ];
        Camera {
            to_viewer: d,
            right,
            up,
            scale: 1.0,
            offset: (0.0, 0.0),
        }
    }

    /// Screen coordinates before fitting (m).
    fn raw(&self, p: [f64; 3]) -> (f64, f64) {
        (dot(p, self.right), dot(p, self.up))
    }

    /// Fits `points` into `area` with a margin.
    fn fit(&mut self, points: &[[f64; 3]], area: &Rect, margin: f64) {
        let (mut s0, mut s1, mut t0, mut t1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &p in points {
            let (s, t) = self.raw(p);
            s0 = s0.min(s);
            s1 = s1.max(s);
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
        let w = (area.width() as f64 - 2.0 * margin).max(10.0);
        let h = (area.height() as f64 - 2.0 * margin).max(10.0);
        let ds = (s1 - s0).max(1e-9);
        let dt = (t1 - t0).max(1e-9);
        self.scale = (w / ds).min(h / dt);
        let cx = area.x0 as f64 + area.width() as f64 / 2.0;
        let cy = area.y0 as f64 + area.height() as f64 / 2.0;
        self.offset = (
            cx - 0.5 * (s0 + s1) * self.scale,
            cy + 0.5 * (t0 + t1) * self.scale,
        );
    }

    /// The pixel of a point.
    fn pixel(&self, p: [f64; 3]) -> (i32, i32) {
        let (s, t) = self.raw(p);
        (
            (self.offset.0 + s * self.scale).round() as i32,
            (self.offset.1 - t * self.scale).round() as i32,
        )
    }

    /// Larger is nearer the viewer.
    fn depth(&self, p: [f64; 3]) -> f64 {
        dot(p, self.to_viewer)
    }
}

/// Whether the quarter section removes the voxel at `p`: beyond the centre towards the
/// viewer in both X and Y.
fn cut(section: Section, p: [f64; 3], centre: [f64; 3], cam: &Camera, tol: [f64; 3]) -> bool {
    section == Section::Quarter
        && (0..2).all(|a| (p[a] - centre[a]) * cam.to_viewer[a].signum() > tol[a])
}

pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    main: &Rect,
    map: &VoxelMap,
    spec: &PlotSpec,
    view: View,
    colors: &[Option<RGBColor>],
    info: &mut PlotInfo,
) -> Result<()> {
    let l = &map.lattice;
    let h = [0.5 * l.step[0], 0.5 * l.step[1], 0.5 * l.step[2]];
    let mut cam = Camera::new(view);
    let lo = l.origin;
    let hi = l.upper();
    let mut extent: Vec<[f64; 3]> = Vec::new();
    for c in 0..8 {
        let pick = |a: usize| {
            if c & (1 << a) == 0 {
                lo[a] - h[a]
            } else {
                hi[a] + h[a]
            }
        };
        extent.push([pick(0), pick(1), pick(2)]);
    }
    let frame_box = spec.frame.as_ref().and_then(frame_corners);
    if let Some(b) = &frame_box {
        extent.extend(b);
    }
    cam.fit(&extent, main, 40.0);

    let centre = l.centre();
    let tol = [1e-6 * l.step[0], 1e-6 * l.step[1], 1e-6 * l.step[2]];
    let mut drawn: Vec<usize> = (0..map.len())
        .filter(|&r| colors[r].is_some() && !cut(spec.section, map.positions[r], centre, &cam, tol))
        .collect();
    let present: HashSet<[usize; 3]> = drawn.iter().map(|&r| map.index[r]).collect();
    drawn.sort_by(|&a, &b| {
        cam.depth(map.positions[a])
            .total_cmp(&cam.depth(map.positions[b]))
    });

    for (r, p) in map.positions.iter().enumerate() {
        info.pixels[r] = Some(cam.pixel([p[0], p[1], p[2] + h[2]]));
        if colors[r].is_some() && cut(spec.section, *p, centre, &cam, tol) {
            info.colors[r] = None;
        }
    }
    info.drawn = drawn.len();
    info.top_shade = face_shade(2, 1);
    if drawn.is_empty() {
        let at = (main.x0 + main.width() / 2 - 90, main.y0 + main.height() / 2);
        root.draw_text("no voxel to draw", &font(TEXT_FONT), at)
            .map_err(draw_err)?;
    }

    // The frame: edges behind everything, pulleys behind or in front of the voxels.
    let scene_depth = cam.depth(centre);
    if let (Some(frame), Some(corners)) = (&spec.frame, &frame_box) {
        for (a, b) in box_edges() {
            let pa = cam.pixel(corners[a]);
            let pb = cam.pixel(corners[b]);
            root.draw(&PathElement::new(vec![pa, pb], FRAME.stroke_width(1)))
                .map_err(draw_err)?;
        }
        draw_pulleys(root, frame, &cam, |d| d <= scene_depth)?;
    }

    let outline =
        l.step.iter().copied().fold(f64::INFINITY, f64::min) * cam.scale >= OUTLINE_MIN_PX;
    for &r in &drawn {
        let Some(base) = colors[r] else { continue };
        let ijk = map.index[r];
        let c = map.positions[r];
        for axis in 0..3 {
            for side in [-1i32, 1] {
                if cam.to_viewer[axis] * side as f64 <= 1e-9 {
                    continue;
                }
                let mut n = ijk;
                let neighbour = if side > 0 {
                    n[axis] += 1;
                    present.contains(&n)
                } else if n[axis] > 0 {
                    n[axis] -= 1;
                    present.contains(&n)
                } else {
                    false
                };
                if neighbour {
                    continue;
                }
                let quad = face(c, h, axis, side);
                let pts: Vec<(i32, i32)> = quad.iter().map(|&q| cam.pixel(q)).collect();
                let fill = shade(base, face_shade(axis, side));
                info.faces += 1;
                root.draw(&Polygon::new(pts.clone(), fill.filled()))
                    .map_err(draw_err)?;
                if outline {
                    let mut ring = pts;
                    ring.push(ring[0]);
                    root.draw(&PathElement::new(ring, shade(fill, 0.6).stroke_width(1)))
                        .map_err(draw_err)?;
                }
            }
        }
    }

    if let Some(frame) = &spec.frame {
        draw_pulleys(root, frame, &cam, |d| d > scene_depth)?;
    }
    draw_triad(root, main, &cam)
}

/// The four corners of the face of the box centred at `c` with half sizes `h` whose
/// outward normal is `side` along `axis`, in order around the face.
fn face(c: [f64; 3], h: [f64; 3], axis: usize, side: i32) -> [[f64; 3]; 4] {
    let (u, v) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let mut out = [[0.0; 3]; 4];
    for (k, (su, sv)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        let mut p = c;
        p[axis] += side as f64 * h[axis];
        p[u] += su * h[u];
        p[v] += sv * h[v];
        out[k] = p;
    }
    out
}

/// The corners of the box spanned by the pulleys (corner `k` takes the upper bound on
/// axis `a` when bit `a` of `k` is set).
fn frame_corners(frame: &Frame) -> Option<Vec<[f64; 3]>> {
    let first = frame.pulleys.first()?.1;
    let (mut lo, mut hi) = (first, first);
    for (_, p) in &frame.pulleys {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    Some(
        (0..8)
            .map(|k| [0, 1, 2].map(|a| if k & (1 << a) == 0 { lo[a] } else { hi[a] }))
            .collect(),
    )
}

/// The 12 edges of a box as pairs of corner indices (corners as in [`frame_corners`]).
fn box_edges() -> Vec<(usize, usize)> {
    let mut e = Vec::new();
    for k in 0..8usize {
        for a in 0..3 {
            if k & (1 << a) == 0 {
                e.push((k, k | (1 << a)));
            }
        }
    }
    e
}

fn draw_pulleys<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    cam: &Camera,
    which: impl Fn(f64) -> bool,
) -> Result<()> {
    for (name, p) in &frame.pulleys {
        if !which(cam.depth(*p)) {
            continue;
        }
        let px = cam.pixel(*p);
        root.draw(&Circle::new(px, 5, PULLEY.filled()))
            .map_err(draw_err)?;
        root.draw_text(name, &font(TEXT_FONT).color(&PULLEY), (px.0 + 8, px.1 - 18))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The directions of X, Y and Z, bottom left of the view.
fn draw_triad<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    main: &Rect,
    cam: &Camera,
) -> Result<()> {
    let o = (main.x0 + 50, main.y1 - 50);
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        let mut e = [0.0; 3];
        e[a] = 1.0;
        let (s, t) = cam.raw(e);
        let tip = (
            o.0 + (s * 36.0).round() as i32,
            o.1 - (t * 36.0).round() as i32,
        );
        root.draw(&PathElement::new(vec![o, tip], INK.stroke_width(2)))
            .map_err(draw_err)?;
        let label = (
            o.0 + (s * 48.0).round() as i32 - 4,
            o.1 - (t * 48.0).round() as i32 - 8,
        );
        root.draw_text(name, &font(TEXT_FONT), label)
            .map_err(draw_err)?;
    }
    Ok(())
}
