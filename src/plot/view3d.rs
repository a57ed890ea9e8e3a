//! A 3D view: an orthographic projection of the drawn voxels as shaded cubes. Faces
//! turned away from the viewer and faces shared by two drawn voxels are skipped; the
//! rest are painted from the farthest voxel to the nearest (painter's algorithm, exact
//! for equal cubes on a grid). The frame's edges and pulleys are drawn when known.

use super::color::{shade, FLOOR, FRAME, FRAME_BACK, INK, PULLEY};
use super::{
    draw_err, fmt_num, font, nice_ticks, Frame, PixelBox, PlotInfo, PlotSpec, Rect, Section, View,
    VoxelMap, TEXT_FONT,
};
use crate::error::Result;
use crate::voxel_map::{axis_name, Cell};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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
    // Per row its box; on a full lattice the step cube around the point.
    let cells: Vec<Cell> = map.cells().unwrap_or_else(|| {
        map.positions
            .iter()
            .map(|p| [0, 1, 2].map(|a| [p[a] - h[a], p[a] + h[a]]))
            .collect()
    });
    let uniform = cells
        .iter()
        .zip(&map.positions)
        .all(|(c, p)| (0..3).all(|a| c[a][0] == p[a] - h[a] && c[a][1] == p[a] + h[a]));
    let mut cam = Camera::new(view);

    // The scene's box: every voxel and the frame.
    let mut bounds = [[f64::MAX, f64::MIN]; 3];
    let mut grow = |p: [f64; 3]| {
        for a in 0..3 {
            bounds[a][0] = bounds[a][0].min(p[a]);
            bounds[a][1] = bounds[a][1].max(p[a]);
        }
    };
    for c in &cells {
        grow([c[0][0], c[1][0], c[2][0]]);
        grow([c[0][1], c[1][1], c[2][1]]);
    }
    let frame_box = spec.frame.as_ref().and_then(frame_corners);
    if let Some(b) = &frame_box {
        b.iter().for_each(|&p| grow(p));
    }
    let extent = box_corners(bounds);
    cam.fit(&extent, main, 60.0);

    let centre = l.centre();
    let tol = [1e-6 * l.step[0], 1e-6 * l.step[1], 1e-6 * l.step[2]];
    let mut drawn: Vec<usize> = (0..map.len())
        .filter(|&r| colors[r].is_some() && !cut(spec.section, map.positions[r], centre, &cam, tol))
        .collect();
    let present: HashSet<[usize; 3]> = drawn.iter().map(|&r| map.index[r]).collect();
    let mid = |c: &Cell| [0, 1, 2].map(|a| 0.5 * (c[a][0] + c[a][1]));
    drawn.sort_by(|&a, &b| {
        cam.depth(mid(&cells[a]))
            .total_cmp(&cam.depth(mid(&cells[b])))
    });

    for (r, c) in cells.iter().enumerate() {
        let m = mid(c);
        info.pixels[r] = Some(cam.pixel([m[0], m[1], c[2][1]]));
        if colors[r].is_some() && cut(spec.section, map.positions[r], centre, &cam, tol) {
            info.colors[r] = None;
        }
    }
    info.drawn = drawn.len();
    info.top_shade = face_shade(2, 1);
    if drawn.is_empty() {
        let at = (main.x0 + main.width() / 2 - 90, main.y0 + main.height() / 2);
        root.draw_text("no voxel to draw", &font(TEXT_FONT), at)
            .map_err(draw_err)?;
    } else {
        let mut vb = [[f64::MAX, f64::MIN]; 3];
        for &r in &drawn {
            for a in 0..3 {
                vb[a][0] = vb[a][0].min(cells[r][a][0]);
                vb[a][1] = vb[a][1].max(cells[r][a][1]);
            }
        }
        let px: Vec<(i32, i32)> = box_corners(vb).iter().map(|&p| cam.pixel(p)).collect();
        info.voxel_box = Some((
            (
                px.iter().map(|p| p.0).min().unwrap_or(0),
                px.iter().map(|p| p.1).min().unwrap_or(0),
            ),
            (
                px.iter().map(|p| p.0).max().unwrap_or(0),
                px.iter().map(|p| p.1).max().unwrap_or(0),
            ),
        ));
    }

    // Behind everything: the floor grid and the axes; the frame's edges at its far
    // corner and the pulleys behind the voxels' centre.
    let axis_labels = draw_axes(root, &cam, bounds, info)?;
    let scene_depth = cam.depth(centre);
    let far = frame_box.as_ref().map(|corners| {
        (0..8)
            .min_by(|&a, &b| cam.depth(corners[a]).total_cmp(&cam.depth(corners[b])))
            .unwrap_or(0)
    });
    if let (Some(frame), Some(corners), Some(far)) = (&spec.frame, &frame_box, far) {
        for (a, b) in box_edges()
            .into_iter()
            .filter(|&(a, b)| a == far || b == far)
        {
            let pts = vec![cam.pixel(corners[a]), cam.pixel(corners[b])];
            root.draw(&PathElement::new(pts, FRAME_BACK.stroke_width(1)))
                .map_err(draw_err)?;
        }
        draw_pulleys(root, frame, &cam, |d| d <= scene_depth)?;
    }

    let smallest = |r: usize| {
        (0..3)
            .map(|a| cells[r][a][1] - cells[r][a][0])
            .fold(f64::INFINITY, f64::min)
    };
    for &r in &drawn {
        let Some(base) = colors[r] else { continue };
        let ijk = map.index[r];
        let c = mid(&cells[r]);
        let half = [0, 1, 2].map(|a| 0.5 * (cells[r][a][1] - cells[r][a][0]));
        let outline = smallest(r) * cam.scale >= OUTLINE_MIN_PX;
        for axis in 0..3 {
            for side in [-1i32, 1] {
                if cam.to_viewer[axis] * side as f64 <= 1e-9 {
                    continue;
                }
                // NB: a face shared with a drawn neighbour is hidden; with cells of
                // several sizes (a refined map) every face is painted, far to near.
                if uniform {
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
                }
                let quad = face(c, half, axis, side);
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

    // On top: the frame's other edges, the nearer pulleys, every pulley's label.
    if let (Some(frame), Some(corners), Some(far)) = (&spec.frame, &frame_box, far) {
        for (a, b) in box_edges()
            .into_iter()
            .filter(|&(a, b)| a != far && b != far)
        {
            let pts = vec![cam.pixel(corners[a]), cam.pixel(corners[b])];
            root.draw(&PathElement::new(pts, FRAME.stroke_width(1)))
                .map_err(draw_err)?;
        }
        draw_pulleys(root, frame, &cam, |d| d > scene_depth)?;
        draw_pulley_labels(root, frame, &cam, &axis_labels, scene_depth, info)?;
    }
    Ok(())
}

/// The 8 corners of the box `b` (per axis low, high), corner `k` taking the high end
/// on axis `a` when bit `a` of `k` is set.
fn box_corners(b: [[f64; 2]; 3]) -> Vec<[f64; 3]> {
    (0..8)
        .map(|k| [0, 1, 2].map(|a| b[a][usize::from(k & (1 << a) != 0)]))
        .collect()
}

/// At most one tick label every this many pixels along an axis.
const TICK_GAP_PX: f64 = 50.0;

/// The box of `text` drawn at `at` with the anchor `pos`.
fn text_box<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    pos: Pos,
    at: (i32, i32),
) -> Result<PixelBox> {
    let (w, h) = root
        .estimate_text_size(text, &font(TEXT_FONT))
        .map_err(draw_err)?;
    let (w, h) = (w as i32, h as i32);
    let x0 = match pos.h_pos {
        HPos::Left => at.0,
        HPos::Right => at.0 - w,
        HPos::Center => at.0 - w / 2,
    };
    let y0 = match pos.v_pos {
        VPos::Top => at.1,
        VPos::Bottom => at.1 - h,
        VPos::Center => at.1 - h / 2,
    };
    Ok(((x0, y0), (x0 + w, y0 + h)))
}

/// A floor grid at the scene's lowest z and three axes with ticks and labels in
/// metres: x and y along the two floor edges nearest the viewer, z up the floor
/// corner at the left of the picture.
fn draw_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cam: &Camera,
    b: [[f64; 2]; 3],
    info: &mut PlotInfo,
) -> Result<Vec<PixelBox>> {
    let mut boxes = Vec::new();
    let near = [0, 1, 2].map(|a| b[a][usize::from(cam.to_viewer[a] > 0.0)]);
    let far = [0, 1, 2].map(|a| b[a][usize::from(cam.to_viewer[a] <= 0.0)]);
    let z0 = b[2][0];
    // Each axis as (from, to) in metres.
    let mut lines: [([f64; 3], [f64; 3]); 3] = [
        ([b[0][0], near[1], z0], [b[0][1], near[1], z0]),
        ([near[0], b[1][0], z0], [near[0], b[1][1], z0]),
        ([0.0; 3], [0.0; 3]),
    ];
    // z rises at the side corner (near x with far y, or far x with near y) further left.
    let (c1, c2) = ([near[0], far[1], z0], [far[0], near[1], z0]);
    let zc = if cam.pixel(c1).0 <= cam.pixel(c2).0 {
        c1
    } else {
        c2
    };
    lines[2] = (zc, [zc[0], zc[1], b[2][1]]);
    let screen_centre = cam.pixel([0, 1, 2].map(|a| 0.5 * (b[a][0] + b[a][1])));

    let mut ticks: [Vec<f64>; 3] = Default::default();
    for a in 0..3 {
        let (p, q) = (cam.pixel(lines[a].0), cam.pixel(lines[a].1));
        let len = (((q.0 - p.0).pow(2) + (q.1 - p.1).pow(2)) as f64).sqrt();
        let most = ((len / TICK_GAP_PX).floor() as usize).clamp(2, 10);
        ticks[a] = nice_ticks(b[a][0], b[a][1], most);
    }
    // The floor grid, under everything.
    for (a, other) in [(0usize, 1usize), (1, 0)] {
        for &v in &ticks[a] {
            let mut p = [0.0, 0.0, z0];
            let mut q = p;
            p[a] = v;
            q[a] = v;
            p[other] = b[other][0];
            q[other] = b[other][1];
            root.draw(&PathElement::new(
                vec![cam.pixel(p), cam.pixel(q)],
                FLOOR.stroke_width(1),
            ))
            .map_err(draw_err)?;
        }
    }
    for a in 0..3 {
        let (from, to) = lines[a];
        let (p, q) = (cam.pixel(from), cam.pixel(to));
        root.draw(&PathElement::new(vec![p, q], INK.stroke_width(1)))
            .map_err(draw_err)?;
        // Ticks point away from the scene's centre on the screen.
        let m = ((p.0 + q.0) / 2, (p.1 + q.1) / 2);
        let (dx, dy) = (
            (m.0 - screen_centre.0) as f64,
            (m.1 - screen_centre.1) as f64,
        );
        let (dx, dy) = if a == 2 {
            (-1.0, 0.0)
        } else {
            let n = (dx * dx + dy * dy).sqrt().max(1e-9);
            (dx / n, dy / n)
        };
        let anchor = Pos::new(
            if dx < -0.4 {
                HPos::Right
            } else if dx > 0.4 {
                HPos::Left
            } else {
                HPos::Center
            },
            if dy > 0.4 {
                VPos::Top
            } else if dy < -0.4 {
                VPos::Bottom
            } else {
                VPos::Center
            },
        );
        let at =
            |t: (i32, i32), d: f64| (t.0 + (dx * d).round() as i32, t.1 + (dy * d).round() as i32);
        for &v in &ticks[a] {
            let mut w = from;
            w[a] = v;
            let t = cam.pixel(w);
            root.draw(&PathElement::new(vec![t, at(t, 6.0)], INK.stroke_width(1)))
                .map_err(draw_err)?;
            let label = fmt_num(v, 6);
            root.draw_text(&label, &font(TEXT_FONT).pos(anchor), at(t, 9.0))
                .map_err(draw_err)?;
            boxes.push(text_box(root, &label, anchor, at(t, 9.0))?);
        }
        let name = format!("{} (m)", axis_name(a));
        let off = if a == 2 { 0.0 } else { 34.0 };
        let label_at = if a == 2 {
            let top = cam.pixel(to);
            (top.0, top.1 - 14)
        } else {
            at(m, off)
        };
        let pos = if a == 2 {
            Pos::new(HPos::Center, VPos::Bottom)
        } else {
            anchor
        };
        root.draw_text(&name, &font(TEXT_FONT).pos(pos), label_at)
            .map_err(draw_err)?;
        boxes.push(text_box(root, &name, pos, label_at)?);
    }
    info.axis_ticks = ticks;
    Ok(boxes)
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
    for (_, p) in &frame.pulleys {
        if which(cam.depth(*p)) {
            root.draw(&Circle::new(cam.pixel(*p), 5, PULLEY.filled()))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Whether two pixel boxes (top left, bottom right) overlap.
fn overlap(a: PixelBox, b: PixelBox) -> bool {
    a.0 .0 < b.1 .0 && b.0 .0 < a.1 .0 && a.0 .1 < b.1 .1 && b.0 .1 < a.1 .1
}

/// How far (px) a pulley's label may be pushed to clear the voxels and other labels.
const MAX_LABEL_PUSH: f64 = 240.0;

/// Each pulley's name beside it, away from the voxels: pushed outwards from the
/// voxels' centre on the screen until it clears their box and the labels already
/// placed (or has moved [`MAX_LABEL_PUSH`] px). A pulley whose marker falls on the
/// voxels' box is labelled "(behind)" or "(in front)", so that it does not read as a
/// pulley inside the workspace.
fn draw_pulley_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    cam: &Camera,
    axis_labels: &[PixelBox],
    scene_depth: f64,
    info: &mut PlotInfo,
) -> Result<()> {
    let style = font(TEXT_FONT).color(&PULLEY);
    let voxels = info.voxel_box;
    let centre = voxels.map_or(
        info.pixels.first().copied().flatten().unwrap_or((0, 0)),
        |b| ((b.0 .0 + b.1 .0) / 2, (b.0 .1 + b.1 .1) / 2),
    );
    for (name, p) in &frame.pulleys {
        let px = cam.pixel(*p);
        // NB: a pulley behind the voxels is not drawn; its label, placed off them,
        // says so, or it would read as a pulley inside the workspace.
        // The same for one in front of them: its marker lies over the voxels.
        let over = voxels.is_some_and(|v| overlap((px, (px.0 + 1, px.1 + 1)), v));
        let label = match (over, cam.depth(*p) <= scene_depth) {
            (true, true) => format!("{name} (behind)"),
            (true, false) => format!("{name} (in front)"),
            (false, _) => name.clone(),
        };
        let name = &label;
        let (tw, th) = root.estimate_text_size(name, &style).map_err(draw_err)?;
        let (tw, th) = (tw as i32, th as i32);
        let (dx, dy) = ((px.0 - centre.0) as f64, (px.1 - centre.1) as f64);
        let n = (dx * dx + dy * dy).sqrt();
        let (dx, dy) = if n < 1.0 {
            (1.0, -1.0)
        } else {
            (dx / n, dy / n)
        };
        let place = |d: f64| {
            // The box's corner nearest the pulley sits `d` px from it along (dx, dy).
            let cx = px.0 as f64 + dx * d + dx.signum() * 0.5 * tw as f64;
            let cy = px.1 as f64 + dy * d + dy.signum() * 0.5 * th as f64;
            let x0 = (cx - 0.5 * tw as f64).round() as i32;
            let y0 = (cy - 0.5 * th as f64).round() as i32;
            ((x0, y0), (x0 + tw, y0 + th))
        };
        let mut d = 8.0;
        let mut at = place(d);
        while d < MAX_LABEL_PUSH
            && (voxels.is_some_and(|v| overlap(at, v))
                || info.labels.iter().any(|l| overlap(at, l.1))
                || axis_labels.iter().any(|&l| overlap(at, l)))
        {
            d += 4.0;
            at = place(d);
        }
        if d > 8.0 && cam.depth(*p) > scene_depth {
            // Pushed away: a leader line says whose label it is (not for a pulley
            // behind the voxels, whose line would cross them).
            let c = ((at.0 .0 + at.1 .0) / 2, (at.0 .1 + at.1 .1) / 2);
            let end = (
                c.0 - (dx * 0.5 * tw as f64).round() as i32,
                c.1 - (dy * 0.5 * th as f64).round() as i32,
            );
            root.draw(&PathElement::new(vec![px, end], PULLEY.stroke_width(1)))
                .map_err(draw_err)?;
        }
        root.draw_text(name, &style, at.0).map_err(draw_err)?;
        info.labels.push((name.clone(), at));
    }
    Ok(())
}
