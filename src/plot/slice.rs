//! A slice: one grid plane as a heat map, axes in metres, cells of infeasible points
//! light grey and of poses that could not be evaluated dark grey. In a refined map
//! each point fills its own cell (see [`VoxelMap::own_cells`]), the coarse ones first.

use super::color::{GRID, INFEASIBLE, INVALID};
use super::{draw_err, fmt_num, font, PlotInfo, Rect, Slice, VoxelMap, TEXT_FONT};
use crate::error::{Error, Result};
use crate::voxel_map::{axis_name, PointStatus};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The two in-plane axes of a slice across `axis`: (horizontal, vertical).
pub(super) fn plane_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// The lattice index of the slice's plane, or a usage error naming the planes there are.
pub(super) fn plane_index(map: &VoxelMap, s: Slice) -> Result<usize> {
    let l = &map.lattice;
    l.plane(s.axis, s.value).ok_or_else(|| {
        Error::option(
            "slice",
            format!("{}={}", axis_name(s.axis), s.value),
            format!(
                "no grid plane there: {} = {}..{} m in steps of {} m",
                axis_name(s.axis),
                fmt_num(l.origin[s.axis], 6),
                fmt_num(l.upper()[s.axis], 6),
                fmt_num(l.step[s.axis], 6)
            ),
        )
    })
}

/// The coordinate of the slice's grid plane (m).
pub(super) fn plane_value(map: &VoxelMap, s: Slice) -> Result<f64> {
    Ok(map.lattice.coordinate(s.axis, plane_index(map, s)?))
}

/// The fill of a row that has no colour on the scale: infeasible or not evaluated.
pub(super) fn status_color(map: &VoxelMap, row: usize) -> Option<RGBColor> {
    match map.status[row] {
        PointStatus::Feasible => None,
        PointStatus::Infeasible => Some(INFEASIBLE),
        PointStatus::InvalidPose | PointStatus::SolverError => Some(INVALID),
    }
}

pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    main: &Rect,
    map: &VoxelMap,
    s: Slice,
    colors: &[Option<RGBColor>],
    info: &mut PlotInfo,
) -> Result<()> {
    let k = plane_index(map, s)?;
    let (ua, va) = plane_axes(s.axis);
    let l = &map.lattice;
    let hi = l.upper();
    let (hu, hv) = (0.5 * l.step[ua], 0.5 * l.step[va]);
    let cells = map.own_cells();
    // Per row, its cell in the plane: (u0, u1, v0, v1).
    let cell = |r: usize| match &cells {
        Some(c) => (c[r][ua][0], c[r][ua][1], c[r][va][0], c[r][va][1]),
        None => {
            let (u, v) = (map.positions[r][ua], map.positions[r][va]);
            (u - hu, u + hu, v - hv, v + hv)
        }
    };
    let (mut u0, mut u1) = (l.origin[ua] - hu, hi[ua] + hu);
    let (mut v0, mut v1) = (l.origin[va] - hv, hi[va] + hv);
    if cells.is_some() {
        for r in 0..map.len() {
            let c = cell(r);
            (u0, u1, v0, v1) = (u0.min(c.0), u1.max(c.1), v0.min(c.2), v1.max(c.3));
        }
    }

    // Equal metres per pixel on both axes: fit the plotting area, then pad the margins.
    let (label_x, label_y) = (50, 70);
    let avail_w = (main.width() - label_y - 30).max(50) as f64;
    let avail_h = (main.height() - label_x - 20).max(50) as f64;
    let scale = (avail_w / (u1 - u0)).min(avail_h / (v1 - v0));
    let pw = ((u1 - u0) * scale).round() as i32;
    let ph = ((v1 - v0) * scale).round() as i32;
    let extra_w = (main.width() - label_y - pw).max(0);
    let extra_h = (main.height() - label_x - ph).max(0);
    let area = root.clone().shrink(
        (main.x0, main.y0),
        (main.width() as u32, main.height() as u32),
    );
    let mut chart = ChartBuilder::on(&area)
        .margin_left(extra_w / 2)
        .margin_right(extra_w - extra_w / 2)
        .margin_top(extra_h / 2)
        .margin_bottom(extra_h - extra_h / 2)
        .x_label_area_size(label_x)
        .y_label_area_size(label_y)
        .build_cartesian_2d(u0..u1, v0..v1)
        .map_err(draw_err)?;
    // One label per grid plane, at most one every 45 px (horizontal) or 25 px.
    let ticks = |n: usize, px: i32, gap: i32| n.min((px / gap).max(2) as usize).clamp(2, 11);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(ticks(l.counts[ua], pw, 45))
        .y_labels(ticks(l.counts[va], ph, 25))
        .x_label_formatter(&|v| fmt_num(*v, 3))
        .y_label_formatter(&|v| fmt_num(*v, 3))
        .x_desc(format!("{} (m)", axis_name(ua)))
        .y_desc(format!("{} (m)", axis_name(va)))
        .label_style(font(TEXT_FONT))
        .axis_desc_style(font(TEXT_FONT))
        .draw()
        .map_err(draw_err)?;

    // The rows in the plane (a lattice point without a row has no cell), the largest
    // cells first so that finer ones are drawn over any overlap.
    let mut rows: Vec<usize> = (0..map.len())
        .filter(|&r| map.index[r][s.axis] == k)
        .collect();
    let area_of = |r: usize| {
        let c = cell(r);
        (c.1 - c.0) * (c.3 - c.2)
    };
    rows.sort_by(|&a, &b| area_of(b).total_cmp(&area_of(a)).then(a.cmp(&b)));
    for &r in &rows {
        let (u, v) = (map.positions[r][ua], map.positions[r][va]);
        info.pixels[r] = Some(chart.backend_coord(&(u, v)));
    }
    let rect = |r: usize| {
        let c = cell(r);
        [(c.0, c.2), (c.1, c.3)]
    };
    // Outlines first, so every grid cell is visible; filled cells over them.
    chart
        .draw_series(
            rows.iter()
                .map(|&r| Rectangle::new(rect(r), GRID.stroke_width(1))),
        )
        .map_err(draw_err)?;
    chart
        .draw_series(rows.iter().filter_map(|&r| {
            colors[r]
                .or_else(|| status_color(map, r))
                .map(|c| Rectangle::new(rect(r), c.filled()))
        }))
        .map_err(draw_err)?;
    info.drawn = rows.iter().filter(|&&r| colors[r].is_some()).count();
    Ok(())
}
