//! The picture of a trajectory run: the cable tensions over time with the tension
//! limits, the stretches that are not feasible shaded, and below them the cable speeds.

use super::color::BACKGROUND;
use super::{check_size, draw_err, encode_png, fmt_num, font, register_font, Format};
use super::{TEXT_FONT, TITLE_FONT, TITLE_H};
use crate::error::{Error, Result};
use crate::export::Output;
use crate::trajectory::{SampleRecord, SegmentCheck};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::ops::Range;
use std::path::Path;

/// The shade of a stretch that is not feasible (a light red no line uses).
pub const SHADE_INFEASIBLE: RGBColor = RGBColor(250, 205, 205);

/// The shade of a stretch where the verdict is feasible but the distribution found no
/// tensions (`distribution_failed`).
pub const SHADE_DISTRIBUTION_FAILED: RGBColor = RGBColor(250, 230, 180);

/// The tension limits' lines.
const LIMIT: RGBColor = RGBColor(90, 90, 90);

/// The cables' colours, repeated past the eighth cable.
const CABLE_COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// What the picture shows besides the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPlotSpec {
    /// The title (the path and the distribution, say).
    pub title: String,
    /// Smallest and largest allowed tension (N), drawn as lines.
    pub limits: (f64, f64),
    /// Picture size in pixels (width, height).
    pub size: (u32, u32),
}

/// Where things landed in a trajectory picture.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPlotInfo {
    /// Picture size in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
    /// The time axis' ends (s).
    pub time: (f64, f64),
    /// The tension panel's plotting area in pixels: columns, then rows.
    pub tension_area: (Range<i32>, Range<i32>),
    /// The speed panel's plotting area in pixels: columns, then rows.
    pub speed_area: (Range<i32>, Range<i32>),
    /// The shaded time intervals (s) that are not feasible.
    pub infeasible: Vec<(f64, f64)>,
    /// The shaded time intervals (s) where the distribution failed.
    pub distribution_failed: Vec<(f64, f64)>,
}

impl TrajectoryPlotInfo {
    /// The pixel column of time `t` (s) in both panels.
    pub fn column_of(&self, t: f64) -> i32 {
        let (x, _) = &self.tension_area;
        let (t0, t1) = self.time;
        let f = (t - t0) / (t1 - t0);
        x.start + (f * (x.end - x.start - 1) as f64).round() as i32
    }
}

/// The time intervals a sample stands for: from the midpoint with its predecessor to
/// the midpoint with its successor (the first and last sample reach the path's ends).
fn sample_span(records: &[SampleRecord], k: usize) -> (f64, f64) {
    let t = records[k].time;
    let lo = if k == 0 {
        t
    } else {
        0.5 * (records[k - 1].time + t)
    };
    let hi = if k + 1 == records.len() {
        t
    } else {
        0.5 * (t + records[k + 1].time)
    };
    (lo, hi)
}

/// A time interval (s): start, end.
pub type Stretch = (f64, f64);

/// Joins touching or overlapping intervals (sorted by start).
fn merge(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in v {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// The stretches to shade: each sample that is not feasible over its span; each
/// segment `--between` found infeasible from its first infeasible sub-sample to the
/// segment's end (the halving stops there, so the stretch's end inside is not known);
/// and apart from those, the samples whose distribution failed.
pub fn shaded_stretches(
    records: &[SampleRecord],
    segments: Option<&[SegmentCheck]>,
) -> (Vec<Stretch>, Vec<Stretch>) {
    let mut bad = Vec::new();
    let mut failed = Vec::new();
    for (k, r) in records.iter().enumerate() {
        if !r.feasible {
            bad.push(sample_span(records, k));
        } else if r.tensions.is_empty() {
            failed.push(sample_span(records, k));
        }
    }
    if let Some(segs) = segments {
        for (k, s) in segs.iter().enumerate() {
            if let (Some(t), Some(next)) = (s.infeasible_at, records.get(k + 1)) {
                bad.push((t, next.time));
            }
        }
    }
    (merge(bad), merge(failed))
}

/// A padded axis range holding `values` and `extra`.
fn value_range(values: impl Iterator<Item = f64>, extra: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values
        .chain(extra.iter().copied())
        .filter(|v| v.is_finite())
    {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let d = lo.abs().max(1.0) * 0.1;
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The runs of consecutive samples where `value(record)` has cable `i`'s value.
fn runs(
    records: &[SampleRecord],
    i: usize,
    value: impl Fn(&SampleRecord) -> &[f64],
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for r in records {
        match value(r).get(i) {
            Some(&v) if v.is_finite() => out.last_mut().unwrap().push((r.time, v)),
            _ => {
                if !out.last().unwrap().is_empty() {
                    out.push(Vec::new());
                }
            }
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// One panel: shaded stretches, horizontal lines, one curve per cable.
#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    records: &[SampleRecord],
    time: (f64, f64),
    range: (f64, f64),
    y_desc: &str,
    shades: &[(&[(f64, f64)], RGBColor)],
    hlines: &[(f64, &str)],
    value: impl Fn(&SampleRecord) -> &[f64] + Copy,
    cables: usize,
) -> Result<(Range<i32>, Range<i32>)> {
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(150)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(time.0..time.1, range.0..range.1)
        .map_err(draw_err)?;
    for (stretches, color) in shades {
        for &(a, b) in stretches.iter() {
            // A stretch of one end sample has no width: give it a pixel or two.
            let w = (time.1 - time.0) * 0.002;
            let (a, b) = if b - a < w { (a - w, b + w) } else { (a, b) };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, range.0), (b, range.1)],
                    color.filled(),
                )))
                .map_err(draw_err)?;
        }
    }
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&|v| fmt_num(*v, 3))
        .y_label_formatter(&|v| fmt_num(*v, 3))
        .x_desc("time (s)")
        .y_desc(y_desc)
        .label_style(font(TEXT_FONT))
        .axis_desc_style(font(TEXT_FONT))
        .draw()
        .map_err(draw_err)?;
    for &(y, _) in hlines {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(time.0, y), (time.1, y)],
                LIMIT.stroke_width(2),
            )))
            .map_err(draw_err)?;
    }
    for i in 0..cables {
        let color = CABLE_COLORS[i % CABLE_COLORS.len()];
        for run in runs(records, i, value) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    run,
                    color.stroke_width(2),
                )))
                .map_err(draw_err)?;
        }
    }
    // The key, right of the plotting area.
    let x = area.dim_in_pixel().0 as i32 - 140;
    let mut keys: Vec<(String, RGBColor)> = hlines
        .iter()
        .filter(|(_, l)| !l.is_empty())
        .map(|(_, l)| (l.to_string(), LIMIT))
        .collect();
    keys.extend((0..cables).map(|i| (format!("cable {}", i + 1), CABLE_COLORS[i % 8])));
    for (k, (label, color)) in keys.iter().enumerate() {
        let y = 20 + 20 * k as i32;
        area.draw(&PathElement::new(
            vec![(x, y), (x + 24, y)],
            color.stroke_width(3),
        ))
        .map_err(draw_err)?;
        area.draw_text(label, &font(TEXT_FONT - 2.0), (x + 32, y - 8))
            .map_err(draw_err)?;
    }
    Ok(chart.plotting_area().get_pixel_range())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    records: &[SampleRecord],
    segments: Option<&[SegmentCheck]>,
    spec: &TrajectoryPlotSpec,
) -> Result<TrajectoryPlotInfo> {
    register_font();
    root.fill(&BACKGROUND).map_err(draw_err)?;
    let (w, h) = spec.size;
    root.draw_text(&spec.title, &font(TITLE_FONT), (12, 10))
        .map_err(draw_err)?;
    let body = root.clone().shrink((0, TITLE_H), (w, h - TITLE_H as u32));
    let (top, bottom) = body.split_vertically((h - TITLE_H as u32) * 3 / 5);
    let cables = records
        .iter()
        .map(|r| r.tensions.len().max(r.speeds.len()))
        .max()
        .unwrap_or(0);
    let time = match (records.first(), records.last()) {
        (Some(a), Some(b)) if b.time > a.time => (a.time, b.time),
        (Some(a), _) => (a.time - 0.5, a.time + 0.5),
        _ => (0.0, 1.0),
    };
    let (bad, failed) = shaded_stretches(records, segments);
    let shades: [(&[(f64, f64)], RGBColor); 2] = [
        (&bad, SHADE_INFEASIBLE),
        (&failed, SHADE_DISTRIBUTION_FAILED),
    ];
    let (tmin, tmax) = spec.limits;
    let trange = value_range(
        records.iter().flat_map(|r| r.tensions.iter().copied()),
        &[tmin, tmax],
    );
    let tension_area = panel(
        &top,
        records,
        time,
        trange,
        "tension (N)",
        &shades,
        &[(tmax, "limits"), (tmin, "")],
        |r| &r.tensions,
        cables,
    )?;
    let srange = value_range(records.iter().flat_map(|r| r.speeds.iter().copied()), &[]);
    let speed_area = panel(
        &bottom,
        records,
        time,
        srange,
        "cable speed (m/s)",
        &shades,
        &[],
        |r| &r.speeds,
        cables,
    )?;
    // The shades' key, under the title.
    let mut x = (w as i32 / 2).max(300);
    for (label, color) in [
        ("not feasible", SHADE_INFEASIBLE),
        ("distribution failed", SHADE_DISTRIBUTION_FAILED),
    ] {
        root.draw(&Rectangle::new([(x, 14), (x + 24, 30)], color.filled()))
            .map_err(draw_err)?;
        root.draw_text(label, &font(TEXT_FONT), (x + 30, 13))
            .map_err(draw_err)?;
        x += 200;
    }
    root.present().map_err(draw_err)?;
    Ok(TrajectoryPlotInfo {
        width: w,
        height: h,
        time,
        tension_area,
        speed_area,
        infeasible: bad,
        distribution_failed: failed,
    })
}

/// The picture as an RGB buffer (3 bytes a pixel, row by row) and where things landed.
pub fn render_trajectory_rgb(
    records: &[SampleRecord],
    segments: Option<&[SegmentCheck]>,
    spec: &TrajectoryPlotSpec,
) -> Result<(Vec<u8>, TrajectoryPlotInfo)> {
    check_size(spec.size)?;
    let (w, h) = spec.size;
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    let info = {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, records, segments, spec)?
    };
    Ok((buf, info))
}

/// The picture format of `path` for `--plot`: PNG or SVG by extension, else a usage
/// error naming the option.
pub fn plot_format(path: &Path) -> Result<Format> {
    Format::of(path).map_err(|_| {
        Error::option(
            "plot",
            path.display(),
            "unknown picture format: expected a .png or .svg file name",
        )
    })
}

/// Draws the run and writes it to `path` (PNG or SVG by extension; the file appears
/// only when complete).
pub fn write_trajectory_plot(
    records: &[SampleRecord],
    segments: Option<&[SegmentCheck]>,
    spec: &TrajectoryPlotSpec,
    path: &Path,
) -> Result<TrajectoryPlotInfo> {
    let format = plot_format(path)?;
    let (bytes, info) = match format {
        Format::Png => {
            let (rgb, info) = render_trajectory_rgb(records, segments, spec)?;
            let mut out = Vec::new();
            encode_png(&mut out, &rgb, spec.size)?;
            (out, info)
        }
        Format::Svg => {
            check_size(spec.size)?;
            let mut text = String::new();
            let info = {
                let root = SVGBackend::with_string(&mut text, spec.size).into_drawing_area();
                draw(&root, records, segments, spec)?
            };
            (text.into_bytes(), info)
        }
    };
    let mut out = Output::create(path)?;
    out.write_all(&bytes)
        .map_err(|e| Error::io("cannot write", path, e))?;
    out.commit()?;
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::SampleStatus;
    use crate::workspace::PointStatus;

    fn record(time: f64, feasible: bool, tension: f64) -> SampleRecord {
        SampleRecord {
            time,
            position: [0.0; 3],
            rpy: [0.0; 3],
            feasible,
            status: if feasible {
                SampleStatus::Point(PointStatus::Feasible)
            } else {
                SampleStatus::Point(PointStatus::Infeasible)
            },
            cause: None,
            tensions: if feasible {
                vec![tension, 2.0 * tension]
            } else {
                vec![]
            },
            lengths: vec![1.0, 1.0],
            speeds: vec![0.1 * time, -0.1 * time],
            margin: None,
            detail: String::new(),
        }
    }

    /// Samples 4 to 6 of 0..=10 (one a second) are not feasible: the band from 3.5 s
    /// to 6.5 s is shaded in both panels, and the feasible times are not.
    #[test]
    fn an_infeasible_stretch_is_shaded_in_both_panels() {
        let records: Vec<SampleRecord> = (0..=10)
            .map(|k| record(k as f64, !(4..=6).contains(&k), 1.0 + 0.1 * k as f64))
            .collect();
        let spec = TrajectoryPlotSpec {
            title: "test".into(),
            limits: (0.5, 4.0),
            size: (1000, 800),
        };
        let (rgb, info) = render_trajectory_rgb(&records, None, &spec).unwrap();
        assert_eq!(info.infeasible, vec![(3.5, 6.5)]);
        assert!(info.distribution_failed.is_empty());
        let pixel = |x: i32, y: i32| {
            let i = (y as usize * 1000 + x as usize) * 3;
            RGBColor(rgb[i], rgb[i + 1], rgb[i + 2])
        };
        let shaded = |area: &(Range<i32>, Range<i32>), t: f64| {
            let x = info.column_of(t);
            // Count the shade's pixels down the column.
            area.1
                .clone()
                .filter(|&y| pixel(x, y) == SHADE_INFEASIBLE)
                .count()
        };
        for area in [&info.tension_area, &info.speed_area] {
            let rows = (area.1.end - area.1.start) as usize;
            for t in [4.0, 5.0, 6.2] {
                assert!(shaded(area, t) > rows * 9 / 10, "t = {t}");
            }
            for t in [1.0, 3.0, 7.0, 9.5] {
                assert_eq!(shaded(area, t), 0, "t = {t}");
            }
        }
    }

    /// `--between`'s finding shades from its time to the segment's end; a
    /// distribution failure has its own shade.
    #[test]
    fn between_findings_and_distribution_failures_are_shaded() {
        let mut records: Vec<SampleRecord> = (0..=4).map(|k| record(k as f64, true, 1.0)).collect();
        records[4].tensions.clear();
        records[4].status = SampleStatus::DistributionFailed;
        let seg = |at: Option<f64>| SegmentCheck {
            sub_samples: 3,
            infeasible_at: at,
            depth_reached: false,
        };
        let segs = [seg(None), seg(Some(1.25)), seg(None), seg(None)];
        let (bad, failed) = shaded_stretches(&records, Some(&segs));
        assert_eq!(bad, vec![(1.25, 2.0)]);
        assert_eq!(failed, vec![(3.5, 4.0)]);
    }

    #[test]
    fn plot_names_must_be_pictures() {
        assert!(plot_format(Path::new("t.png")).is_ok());
        assert!(plot_format(Path::new("t.SVG")).is_ok());
        let e = plot_format(Path::new("t.jpg")).unwrap_err().to_string();
        assert!(e.contains("plot") && e.contains(".png"), "{e}");
    }
}
