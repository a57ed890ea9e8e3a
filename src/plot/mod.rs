//! Pictures of a voxel map, the way the paper shows the workspace: 3D views of the
//! feasible voxels coloured by the largest cable tension (infeasible voxels absent,
//! faces hidden by other voxels not drawn), quarter sections, and slices as heat maps,
//! each with a colour bar in newtons and a legend. PNG or SVG, chosen by extension.
//!
//! Text uses the embedded DejaVu Sans font, so pictures render alike on any machine.

pub mod color;
mod slice;
pub mod trajectory;
mod view3d;

pub use crate::voxel_map::{Column, Lattice, VoxelMap};

use crate::config::Config;
use crate::error::{Error, Result};
use crate::export::Output;
use crate::voxel_map::axis_name;
use color::{colormap, BACKGROUND, FEASIBLE, INFEASIBLE, INK, INTERFERENCE, INVALID};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

/// Default picture size in pixels (width, height).
pub const DEFAULT_SIZE: (u32, u32) = (1000, 800);

/// Smallest and largest picture side in pixels.
pub const SIZE_LIMITS: (u32, u32) = (300, 8000);

/// Height of the title band (px).
const TITLE_H: i32 = 44;
/// Width of the colour-bar band on the right (px).
const BAR_BAND_W: i32 = 170;
/// Height of one legend line (px).
const LINE_H: i32 = 22;
/// Font size of the title, the legend and labels (px).
const TITLE_FONT: f64 = 22.0;
const TEXT_FONT: f64 = 16.0;

/// Where the 3D views look from. Each names the face of the workspace it shows
/// straight on: `front-x` looks at the +X face from the +X side (turned 30 degrees
/// towards -Y and 25 degrees from above), `back-x` at the -X face, `front-y` at the
/// +Y face, `back-y` at the -Y face; `iso` looks from (+X, -Y, +Z) at 35 degrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From (+X, -Y, +Z), the isometric direction.
    Iso,
    /// At the +X face.
    FrontX,
    /// At the -X face.
    BackX,
    /// At the +Y face.
    FrontY,
    /// At the -Y face.
    BackY,
}

impl View {
    /// Every view, in the order of their names.
    pub const ALL: [View; 5] = [
        View::Iso,
        View::FrontX,
        View::BackX,
        View::FrontY,
        View::BackY,
    ];

    /// The name on the command line: `iso`, `front-x`, `back-x`, `front-y`, `back-y`.
    pub fn name(self) -> &'static str {
        match self {
            View::Iso => "iso",
            View::FrontX => "front-x",
            View::BackX => "back-x",
            View::FrontY => "front-y",
            View::BackY => "back-y",
        }
    }

    /// Azimuth and elevation of the direction towards the viewer (degrees).
    pub fn angles(self) -> (f64, f64) {
        match self {
            View::Iso => (-45.0, 35.264),
            View::FrontX => (-30.0, 25.0),
            View::BackX => (150.0, 25.0),
            View::FrontY => (60.0, 25.0),
            View::BackY => (-120.0, 25.0),
        }
    }

    /// What the legend says about the view.
    pub fn describe(self) -> &'static str {
        match self {
            View::Iso => "seen from +X, -Y, +Z",
            View::FrontX => "front along X: the +X face",
            View::BackX => "back along X: the -X face",
            View::FrontY => "front along Y: the +Y face",
            View::BackY => "back along Y: the -Y face",
        }
    }
}

/// A plane of the grid: `x`, `y` or `z` at a coordinate (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slice {
    /// 0, 1 or 2 for x, y, z.
    pub axis: usize,
    /// The coordinate (m); the grid plane within half a step of it is drawn.
    pub value: f64,
}

/// A 3D view or a slice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// Shaded voxels seen from a direction.
    View(View),
    /// A heat map of one grid plane.
    Slice(Slice),
}

/// Which voxels a 3D view leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Section {
    /// None: the whole map.
    #[default]
    Full,
    /// The quarter nearest the viewer (beyond the centre in X and in Y, full height)
    /// is cut away, showing the inside.
    Quarter,
}

impl Section {
    /// Every section, in the order the help lists them.
    pub const ALL: [Section; 2] = [Section::Full, Section::Quarter];

    /// The section's name: `full` or `quarter`.
    pub fn name(self) -> &'static str {
        match self {
            Section::Full => "full",
            Section::Quarter => "quarter",
        }
    }
}

/// What gives a voxel its colour.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Coloring {
    /// One colour for every feasible voxel.
    Feasible,
    /// A numeric column of the map, `max_tension` by default.
    Column(String),
}

/// The robot frame, for drawing its pulleys and stating its tension limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Pulley name and the point where its cable enters it (m).
    pub pulleys: Vec<(String, [f64; 3])>,
    /// Smallest and largest allowed tension (N).
    pub limits: (f64, f64),
    /// Where the frame came from, for the legend.
    pub source: String,
}

impl Frame {
    /// The frame of a config; `source` names it in the legend.
    pub fn from_config(config: &Config, source: &str) -> Frame {
        Frame {
            pulleys: config
                .routes
                .iter()
                .map(|r| {
                    let p = r.pulley.point;
                    (r.name.clone(), [p.x, p.y, p.z])
                })
                .collect(),
            limits: (config.limits.min, config.limits.max),
            source: source.to_string(),
        }
    }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// A 3D view or a slice.
    pub kind: Kind,
    /// The section of a 3D view.
    pub section: Section,
    /// What colours the voxels.
    pub coloring: Coloring,
    /// The frame, when known.
    pub frame: Option<Frame>,
    /// Picture size in pixels (width, height).
    pub size: (u32, u32),
    /// The colour scale's ends; the feasible voxels' smallest and largest value when
    /// `None`.
    pub range: Option<(f64, f64)>,
}

impl Default for PlotSpec {
    /// The isometric view of the whole map, coloured by `max_tension`.
    fn default() -> Self {
        PlotSpec {
            kind: Kind::View(View::Iso),
            section: Section::Full,
            coloring: Coloring::Column("max_tension".into()),
            frame: None,
            size: DEFAULT_SIZE,
            range: None,
        }
    }
}

/// A pixel box: its top left and bottom right pixels.
pub type PixelBox = ((i32, i32), (i32, i32));

/// Where things landed in a picture, for checking it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotInfo {
    /// Picture size in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
    /// The colour scale's ends, when voxels are coloured by a column.
    pub scale: Option<(f64, f64)>,
    /// The colour bar: the pixel at its low end (bottom row) and at its high end (top row).
    pub colorbar: Option<((i32, i32), (i32, i32))>,
    /// Per map row, a pixel that shows it: the cell centre in a slice (rows in the
    /// plane), the centre of the top face in a 3D view (whether drawn or not).
    pub pixels: Vec<Option<(i32, i32)>>,
    /// Per map row, whether it was drawn and with which colour (before shading).
    pub colors: Vec<Option<RGBColor>>,
    /// The top face's shading factor in 3D views (1 in slices).
    pub top_shade: f64,
    /// Number of voxels drawn.
    pub drawn: usize,
    /// Number of voxel faces painted (3D views): those facing the viewer and not
    /// shared with another drawn voxel.
    pub faces: usize,
    /// The values labelled on the colour bar.
    pub bar_ticks: Vec<f64>,
    /// The values labelled on the x, y and z axes of a 3D view (empty in slices).
    pub axis_ticks: [Vec<f64>; 3],
    /// The pixel box (top left, bottom right) of the drawn voxels in a 3D view.
    pub voxel_box: Option<PixelBox>,
    /// The pulley labels of a 3D view with their pixel boxes (top left, bottom right).
    pub labels: Vec<(String, PixelBox)>,
    /// The title.
    pub title: String,
}

/// Tick values for an axis over `[lo, hi]`: the multiples in the range of the
/// smallest step of 1, 2 or 5 times a power of ten that gives at most `most` of them
/// (the next finer step when that leaves fewer than two; the ends when none gives
/// two). Empty for a non-finite range.
pub fn nice_ticks(lo: f64, hi: f64, most: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return Vec::new();
    }
    if hi == lo {
        return vec![lo];
    }
    let most = most.max(2);
    let mut exp = ((hi - lo) / most as f64).log10().floor() as i32 - 1;
    // The finest step tried that still gives two ticks, in case the next is too coarse.
    let mut previous: Vec<f64> = Vec::new();
    loop {
        for m in [1.0, 2.0, 5.0] {
            // NB: `k m / 10^-e` for a negative exponent `e`, so that 0.1 m steps give
            // 0.3, not 0.30000000000000004, and labels print short.
            let at = |k: f64| {
                if exp < 0 {
                    k * m / 10f64.powi(-exp)
                } else {
                    k * m * 10f64.powi(exp)
                }
            };
            let step = at(1.0);
            let first = (lo / step - 1e-9).ceil();
            let last = (hi / step + 1e-9).floor();
            let count = last - first + 1.0;
            if count > 1.0 && count <= 1e6 {
                previous = (first as i64..=last as i64)
                    .map(|k| at(k as f64).clamp(lo, hi) + 0.0)
                    .collect();
            }
            if count <= most as f64 {
                return if previous.len() >= 2 {
                    previous
                } else {
                    vec![lo, hi]
                };
            }
        }
        exp += 1;
    }
}

/// The values and colours of the voxels: which rows are drawn, with what colour.
struct Paint {
    label: String,
    unit: &'static str,
    scale: Option<(f64, f64)>,
    colors: Vec<Option<RGBColor>>,
}

/// The unit of a column, by its name ("" when none applies).
pub fn unit_of(column: &str) -> &'static str {
    let digits = |p: &str| {
        column
            .strip_prefix(p)
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    let named = |names: &[&str]| names.contains(&column);
    if named(&[
        "max_tension",
        "min_tension",
        "margin",
        "margin_sigma",
        "worst_margin",
    ]) || digits("t")
        || digits("tp")
    {
        "N"
    } else if named(&[
        "largest_tilt",
        "roll",
        "pitch",
        "yaw",
        "failed_roll",
        "failed_pitch",
        "failed_yaw",
    ]) {
        "rad"
    } else if named(&["x", "y", "z", "min_cable_distance"])
        || digits("l")
        || digits("dl")
        || digits("sag")
    {
        "m"
    } else if digits("k") {
        // k_min, an eigenvalue of the 6 x 6 platform stiffness, has no single unit.
        "N/m"
    } else {
        ""
    }
}

/// Whether row `r` is drawn at all: every row in a 3D view, the plane's rows in a slice.
fn in_picture(map: &VoxelMap, spec: &PlotSpec) -> Result<Vec<bool>> {
    Ok(match spec.kind {
        Kind::View(_) => vec![true; map.len()],
        Kind::Slice(s) => {
            let k = slice::plane_index(map, s)?;
            map.index.iter().map(|ijk| ijk[s.axis] == k).collect()
        }
    })
}

fn paint(map: &VoxelMap, spec: &PlotSpec) -> Result<Paint> {
    match &spec.coloring {
        Coloring::Feasible => Ok(Paint {
            label: "feasible".into(),
            unit: "",
            scale: None,
            colors: (0..map.len())
                .map(|r| map.feasible(r).then_some(FEASIBLE))
                .collect(),
        }),
        Coloring::Column(name) => {
            let col = map.column(name)?;
            // A slice's scale is its plane's range, a 3D view's the whole map's.
            let shown = in_picture(map, spec)?;
            let scale = spec.range.or_else(|| {
                let mut range: Option<(f64, f64)> = None;
                for (r, &v) in col.values.iter().enumerate() {
                    if shown[r] && map.feasible(r) && v.is_finite() {
                        range = Some(range.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
                    }
                }
                range
            });
            let colors = (0..map.len())
                .map(|r| {
                    let v = col.values[r];
                    match scale {
                        Some((lo, hi)) if map.feasible(r) && v.is_finite() => {
                            Some(colormap(color::normalize(v, lo, hi)))
                        }
                        _ => None,
                    }
                })
                .collect();
            Ok(Paint {
                label: name.clone(),
                unit: unit_of(name),
                scale,
                colors,
            })
        }
    }
}

fn draw_err(e: impl std::fmt::Display) -> Error {
    Error::Internal(format!("cannot draw the picture: {e}"))
}

pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font parses; if it ever did not, text would be missing, not wrong.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&INK)
}

/// A number for labels: up to `digits` significant digits, no trailing zeros.
pub fn fmt_num(v: f64, digits: usize) -> String {
    // Grid coordinates such as -0.3 + 3 * 0.1 print as 5.6e-17: that is 0.
    if v.abs() < 1e-12 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            v.to_string()
        };
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn with_unit(label: &str, unit: &str) -> String {
    if unit.is_empty() {
        label.to_string()
    } else {
        format!("{label} ({unit})")
    }
}

/// Draws the picture on `root` (any plotters backend).
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &VoxelMap,
    spec: &PlotSpec,
) -> Result<PlotInfo> {
    register_font();
    let (w, h) = spec.size;
    root.fill(&BACKGROUND).map_err(draw_err)?;
    let paint = paint(map, spec)?;
    let legend = legend_lines(map, spec, &paint);
    let legend_h = LINE_H * legend.len() as i32 + 12;
    let main = Rect {
        x0: 10,
        y0: TITLE_H,
        x1: w as i32 - BAR_BAND_W,
        y1: h as i32 - legend_h,
    };
    let mut info = PlotInfo {
        width: w,
        height: h,
        scale: paint.scale,
        colorbar: None,
        pixels: vec![None; map.len()],
        colors: paint.colors.clone(),
        top_shade: 1.0,
        drawn: 0,
        faces: 0,
        bar_ticks: Vec::new(),
        axis_ticks: Default::default(),
        voxel_box: None,
        labels: Vec::new(),
        title: String::new(),
    };
    let what = format!(
        "{}, {}",
        with_unit(&paint.label, paint.unit),
        cases_shown(map)
    );
    let title = match spec.kind {
        Kind::View(v) => {
            let mut t = format!("{what}, {}", v.describe());
            if spec.section == Section::Quarter {
                t.push_str(", quarter section");
            }
            view3d::draw(root, &main, map, spec, v, &paint.colors, &mut info)?;
            t
        }
        Kind::Slice(s) => {
            slice::draw(root, &main, map, s, &paint.colors, &mut info)?;
            format!(
                "{what}, slice {} = {} m",
                axis_name(s.axis),
                fmt_num(slice::plane_value(map, s)?, 6)
            )
        }
    };
    // A long title gets a smaller font rather than running off the picture.
    let mut size = TITLE_FONT;
    while size > 12.0 {
        let (tw, _) = root
            .estimate_text_size(&title, &font(size))
            .map_err(draw_err)?;
        if tw as i32 <= w as i32 - 28 {
            break;
        }
        size -= 1.0;
    }
    root.draw_text(&title, &font(size), (14, 12))
        .map_err(draw_err)?;
    info.title = title;
    for (k, line) in legend.iter().enumerate() {
        let y = h as i32 - legend_h + 6 + k as i32 * LINE_H;
        root.draw_text(line, &font(TEXT_FONT), (14, y))
            .map_err(draw_err)?;
    }
    // Swatches for what a slice fills besides the colour scale, under the colour bar.
    let swatches = swatches(map, spec)?;
    let swatch_h = 34 * swatches.len() as i32;
    let x = w as i32 - BAR_BAND_W + 30;
    if let Some((lo, hi)) = paint.scale {
        let bar = Rect {
            x0: x,
            y0: TITLE_H + 40,
            x1: x + 28,
            y1: h as i32 - legend_h - 30 - swatch_h,
        };
        let (ends, ticks) = draw_colorbar(root, &bar, lo, hi, &paint)?;
        info.colorbar = Some(ends);
        info.bar_ticks = ticks;
    } else if spec.coloring == Coloring::Feasible {
        swatch(root, (x, TITLE_H + 40), FEASIBLE, "feasible")?;
    }
    for (k, (c, name)) in swatches.iter().enumerate() {
        let y = h as i32 - legend_h - 10 - swatch_h + 34 * k as i32;
        swatch(root, (x, y), *c, name)?;
    }
    root.present().map_err(draw_err)?;
    Ok(info)
}

/// Which load case the colours come from, for the title.
fn cases_shown(map: &VoxelMap) -> String {
    match map.load_cases.as_slice() {
        [] => "no feasible point".into(),
        [one] => format!("load case {one}"),
        [a, b] => format!("worst of load cases {a} and {b}"),
        many => format!("worst of {} load cases", many.len()),
    }
}

/// The status colours a slice fills, with their legend names: infeasible points
/// always, poses that could not be evaluated and interference when the plane has some.
fn swatches(map: &VoxelMap, spec: &PlotSpec) -> Result<Vec<(RGBColor, &'static str)>> {
    let Kind::Slice(_) = spec.kind else {
        return Ok(Vec::new());
    };
    let shown = in_picture(map, spec)?;
    let mut out = vec![(INFEASIBLE, "infeasible")];
    if (0..map.len()).any(|r| shown[r] && slice::status_color(map, r) == Some(INVALID)) {
        out.push((INVALID, "not evaluated"));
    }
    if (0..map.len()).any(|r| shown[r] && slice::status_color(map, r) == Some(INTERFERENCE)) {
        out.push((INTERFERENCE, "interference"));
    }
    Ok(out)
}

fn swatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    c: RGBColor,
    name: &str,
) -> Result<()> {
    root.draw(&Rectangle::new([(x, y), (x + 28, y + 24)], c.filled()))
        .map_err(draw_err)?;
    root.draw(&Rectangle::new(
        [(x, y), (x + 28, y + 24)],
        INK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    root.draw_text(name, &font(TEXT_FONT), (x + 36, y + 4))
        .map_err(draw_err)
}

/// A pixel rectangle, `x0 <= x < x1`, `y0 <= y < y1`.
#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

impl Rect {
    fn width(&self) -> i32 {
        self.x1 - self.x0
    }
    fn height(&self) -> i32 {
        self.y1 - self.y0
    }
}

fn draw_colorbar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bar: &Rect,
    lo: f64,
    hi: f64,
    paint: &Paint,
) -> Result<(PixelBox, Vec<f64>)> {
    let rows = (bar.height() - 1).max(1);
    for k in 0..=rows {
        let t = k as f64 / rows as f64;
        let y = bar.y1 - 1 - k;
        root.draw(&PathElement::new(
            vec![(bar.x0, y), (bar.x1 - 1, y)],
            colormap(t).stroke_width(1),
        ))
        .map_err(draw_err)?;
    }
    root.draw(&Rectangle::new(
        [(bar.x0 - 1, bar.y1 - 1 - rows - 1), (bar.x1, bar.y1)],
        INK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    // Round values (1, 2 or 5 times a power of ten) at their place on the bar; the
    // legend states the exact ends.
    let most = ((bar.height() / 40).max(2) as usize).min(8);
    let ticks = nice_ticks(lo, hi, most);
    for &v in &ticks {
        let t = color::normalize(v, lo, hi);
        let y = bar.y1 - 1 - (t * rows as f64).round() as i32;
        root.draw(&PathElement::new(
            vec![(bar.x1, y), (bar.x1 + 6, y)],
            INK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        root.draw_text(&fmt_num(v, 6), &font(TEXT_FONT), (bar.x1 + 10, y - 8))
            .map_err(draw_err)?;
    }
    let title = with_unit(&paint.label, paint.unit);
    root.draw_text(&title, &font(TEXT_FONT), (bar.x0 - 20, bar.y0 - 30))
        .map_err(draw_err)?;
    let mid = (bar.x0 + bar.x1) / 2;
    Ok((((mid, bar.y1 - 1), (mid, bar.y1 - 1 - rows)), ticks))
}

fn legend_lines(map: &VoxelMap, spec: &PlotSpec, paint: &Paint) -> Vec<String> {
    let l = &map.lattice;
    let hi = l.upper();
    let mut lines = Vec::new();
    let shown = match &spec.coloring {
        Coloring::Feasible => "feasible voxels".to_string(),
        Coloring::Column(c) => format!("coloured by {c}"),
    };
    let of = match spec.kind {
        Kind::Slice(_) if spec.range.is_none() => " over the plane",
        _ => "",
    };
    let range = match paint.scale {
        Some((lo, hi)) => format!(
            ", {} to {}{}{of}",
            fmt_num(lo, 4),
            fmt_num(hi, 4),
            if paint.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", paint.unit)
            }
        ),
        None => String::new(),
    };
    let empty = match spec.kind {
        Kind::View(_) => "infeasible voxels left empty",
        Kind::Slice(_) => "infeasible cells grey",
    };
    lines.push(format!("{shown}{range}; {empty}"));
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let step = if same(l.step[0], l.step[1]) && same(l.step[1], l.step[2]) {
        format!("step {} m", fmt_num(l.step[0], 6))
    } else {
        format!(
            "step {} x {} x {} m",
            fmt_num(l.step[0], 6),
            fmt_num(l.step[1], 6),
            fmt_num(l.step[2], 6)
        )
    };
    // A refined map's points stand for cells of several steps: name both ends.
    let step = match map.own_cells() {
        Some(cells) => {
            let size =
                |c: &crate::voxel_map::Cell| (0..3).map(|a| c[a][1] - c[a][0]).fold(0.0, f64::max);
            let coarse = cells.iter().map(size).fold(0.0, f64::max);
            let fine = l.step.iter().copied().fold(f64::INFINITY, f64::min);
            format!(
                "refined, steps {} to {} m",
                fmt_num(coarse, 6),
                fmt_num(fine, 6)
            )
        }
        None => step,
    };
    lines.push(format!(
        "{} of {} points feasible; {step}; x {}..{}, y {}..{}, z {}..{} m",
        map.feasible_count(),
        map.len(),
        fmt_num(l.origin[0], 6),
        fmt_num(hi[0], 6),
        fmt_num(l.origin[1], 6),
        fmt_num(hi[1], 6),
        fmt_num(l.origin[2], 6),
        fmt_num(hi[2], 6)
    ));
    let mut counts = vec![0usize; map.load_cases.len()];
    for c in map.worst_case.iter().flatten() {
        if let Some(n) = counts.get_mut(*c) {
            *n += 1;
        }
    }
    if !map.load_cases.is_empty() {
        let cases: Vec<String> = map
            .load_cases
            .iter()
            .zip(&counts)
            .map(|(name, n)| format!("{name} ({n})"))
            .collect();
        lines.push(format!("worst load case (points): {}", cases.join(", ")));
    }
    match &spec.frame {
        Some(f) => lines.push(format!(
            "tension limits {} to {} N; pulleys of {}",
            fmt_num(f.limits.0, 6),
            fmt_num(f.limits.1, 6),
            f.source
        )),
        None => lines.push("tension limits: not given (plot with --frame CONFIG)".into()),
    }
    let file = Path::new(&map.source)
        .file_name()
        .map_or_else(|| map.source.clone(), |f| f.to_string_lossy().into_owned());
    lines.push(format!("voxel map {file}"));
    // About 7.5 px a character at the legend's font size.
    let max_chars = ((spec.size.0 as f64 - 28.0) / (0.47 * TEXT_FONT)).max(20.0) as usize;
    lines
        .into_iter()
        .map(|line| {
            if line.chars().count() > max_chars {
                line.chars().take(max_chars - 3).collect::<String>() + "..."
            } else {
                line
            }
        })
        .collect()
}

/// The picture as an RGB buffer (3 bytes a pixel, row by row) and where things landed.
pub fn render_rgb(map: &VoxelMap, spec: &PlotSpec) -> Result<(Vec<u8>, PlotInfo)> {
    check_size(spec.size)?;
    let (w, h) = spec.size;
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    let info = {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, map, spec)?
    };
    Ok((buf, info))
}

/// The picture as PNG bytes.
pub fn render_png(map: &VoxelMap, spec: &PlotSpec) -> Result<(Vec<u8>, PlotInfo)> {
    let (rgb, info) = render_rgb(map, spec)?;
    let mut out = Vec::new();
    encode_png(&mut out, &rgb, spec.size)?;
    Ok((out, info))
}

/// The picture as SVG text.
pub fn render_svg(map: &VoxelMap, spec: &PlotSpec) -> Result<(String, PlotInfo)> {
    check_size(spec.size)?;
    let mut text = String::new();
    let info = {
        let root = SVGBackend::with_string(&mut text, spec.size).into_drawing_area();
        draw(&root, map, spec)?
    };
    Ok((text, info))
}

fn check_size((w, h): (u32, u32)) -> Result<()> {
    let ok = |v: u32| (SIZE_LIMITS.0..=SIZE_LIMITS.1).contains(&v);
    if ok(w) && ok(h) {
        Ok(())
    } else {
        Err(Error::option(
            "size",
            format!("{w}x{h}"),
            format!(
                "expected each side {} to {} pixels",
                SIZE_LIMITS.0, SIZE_LIMITS.1
            ),
        ))
    }
}

/// Encodes RGB pixels as PNG: with a palette when the picture has at most 256
/// colours (smaller files, the same pixels), else as 8-bit RGB.
pub(crate) fn encode_png(out: &mut impl Write, rgb: &[u8], (w, h): (u32, u32)) -> Result<()> {
    let err = |e: png::EncodingError| Error::Internal(format!("cannot encode the PNG: {e}"));
    let mut palette: Vec<[u8; 3]> = Vec::new();
    let mut index_of: std::collections::HashMap<[u8; 3], u8> = std::collections::HashMap::new();
    let mut indices = Vec::with_capacity(rgb.len() / 3);
    for p in rgb.chunks_exact(3) {
        let c = [p[0], p[1], p[2]];
        let i = match index_of.get(&c) {
            Some(&i) => i,
            None if palette.len() < 256 => {
                let i = palette.len() as u8;
                palette.push(c);
                index_of.insert(c, i);
                i
            }
            None => {
                indices.clear();
                break;
            }
        };
        indices.push(i);
    }
    let mut enc = png::Encoder::new(out, w, h);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::High);
    let data = if indices.len() * 3 == rgb.len() {
        enc.set_color(png::ColorType::Indexed);
        enc.set_palette(palette.concat());
        &indices[..]
    } else {
        enc.set_color(png::ColorType::Rgb);
        rgb
    };
    let mut writer = enc.write_header().map_err(err)?;
    writer.write_image_data(data).map_err(err)?;
    writer.finish().map_err(err)
}

/// The picture formats, chosen by the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.png`
    Png,
    /// `.svg`
    Svg,
}

impl Format {
    /// The format of `path` by its extension, or a usage error.
    pub fn of(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(Error::option(
                "output",
                path.display(),
                "unknown picture format: expected a .png or .svg file name",
            )),
        }
    }
}

/// Draws `map` as `spec` says, as the bytes of a `format` file.
pub fn render(map: &VoxelMap, spec: &PlotSpec, format: Format) -> Result<(Vec<u8>, PlotInfo)> {
    match format {
        Format::Png => render_png(map, spec),
        Format::Svg => {
            let (s, info) = render_svg(map, spec)?;
            Ok((s.into_bytes(), info))
        }
    }
}

/// Draws `map` as `spec` says and writes it to `path` (PNG or SVG by extension; the
/// file appears only when complete).
pub fn write_plot(map: &VoxelMap, spec: &PlotSpec, path: &Path) -> Result<PlotInfo> {
    let (bytes, info) = render(map, spec, Format::of(path)?)?;
    let mut out = Output::create(path)?;
    out.write_all(&bytes)
        .map_err(|e| Error::io("cannot write", path, e))?;
    out.commit()?;
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picture_formats_by_extension() {
        for s in Section::ALL {
            assert!(!s.name().is_empty());
        }
        assert_eq!(Format::of(Path::new("a.PNG")).unwrap(), Format::Png);
        assert_eq!(Format::of(Path::new("a.svg")).unwrap(), Format::Svg);
        assert!(Format::of(Path::new("a.jpg")).is_err());
    }

    #[test]
    fn numbers_and_units_for_labels() {
        assert_eq!(fmt_num(5.551115123125783e-17, 3), "0");
        assert_eq!(fmt_num(-0.30000000000000004, 3), "-0.3");
        assert_eq!(fmt_num(3954.98974, 4), "3955");
        assert_eq!(fmt_num(36.0612, 4), "36.06");
        assert_eq!(fmt_num(0.01, 6), "0.01");
        assert_eq!(unit_of("max_tension"), "N");
        assert_eq!(unit_of("t12"), "N");
        assert_eq!(unit_of("dl3"), "m");
        assert_eq!(unit_of("k3"), "N/m");
        assert_eq!(unit_of("k_min"), "");
        assert_eq!(unit_of("tension"), "");
        assert_eq!(unit_of("largest_tilt"), "rad");
        assert_eq!(unit_of("pitch"), "rad");
        assert_eq!(unit_of("tp2"), "N");
        assert_eq!(unit_of("sag4"), "m");
        assert_eq!(unit_of("min_cable_distance"), "m");
    }
}
