//! A box map as a file: reading the CSV that `analyze --certify` writes, drawing a
//! slice of it, and checking a point grid against it.

use super::run::HEADER;
use crate::error::{Error, Result};
use crate::plot::color::{BACKGROUND, FEASIBLE};
use crate::plot::{fmt_num, Slice, VoxelMap};
use crate::voxel_map::{axis_name, PointStatus};
use plotters::prelude::*;
use std::path::Path;

/// What the proof says of one box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxStatus {
    /// Every position inside is feasible.
    In,
    /// No position inside is feasible.
    Out,
    /// Neither could be proven.
    Undecided,
}

/// One row of a box map: the closed box `lo..=hi` (m) and its status.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxRow {
    /// Lower corner (m).
    pub lo: [f64; 3],
    /// Upper corner (m).
    pub hi: [f64; 3],
    /// The status.
    pub status: BoxStatus,
}

impl BoxRow {
    /// Whether `p` lies in the closed box.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|a| self.lo[a] <= p[a] && p[a] <= self.hi[a])
    }
}

/// A box map read from its CSV.
#[derive(Debug, Clone)]
pub struct BoxMap {
    /// The file it came from, for messages and legends.
    pub source: String,
    /// Its rows, in file order.
    pub rows: Vec<BoxRow>,
}

/// Whether the file at `path` starts with the header of a box map (`xmin,xmax,...`).
/// An unreadable file is not one (reading it as a voxel map then says why).
pub fn is_box_map(path: &Path) -> bool {
    use std::io::{BufRead, BufReader};
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut first = String::new();
    if BufReader::new(f).read_line(&mut first).is_err() {
        return false;
    }
    first
        .trim_start_matches('\u{feff}')
        .starts_with("xmin,xmax,")
}

impl BoxMap {
    /// Reads the box map at `path`.
    pub fn read_file(path: &Path) -> Result<BoxMap> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io("cannot read", path, e))?;
        BoxMap::parse(&path.display().to_string(), &text)
    }

    /// Parses the text of a box map; `source` names it in errors.
    pub fn parse(source: &str, text: &str) -> Result<BoxMap> {
        let expected_header = HEADER.trim_end();
        let names: Vec<&str> = expected_header.split(',').collect();
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("").trim_start_matches('\u{feff}');
        if header.trim_end() != expected_header {
            return Err(Error::data(
                source,
                Some(1),
                None,
                format!("the header is `{}`", header.trim_end()),
                format!("the box-map header `{expected_header}`"),
            ));
        }
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let n = Some(i as u64 + 2);
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != names.len() {
                return Err(Error::data(
                    source,
                    n,
                    None,
                    format!("{} fields", f.len()),
                    format!("{} fields, as the header", names.len()),
                ));
            }
            let mut v = [0.0; 6];
            for (k, slot) in v.iter_mut().enumerate() {
                *slot = f[k]
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        Error::data(
                            source,
                            n,
                            Some(names[k]),
                            format!("`{}` is not a finite number", f[k]),
                            "a coordinate in metres",
                        )
                    })?;
            }
            let (lo, hi) = ([v[0], v[2], v[4]], [v[1], v[3], v[5]]);
            if let Some(a) = (0..3).find(|&a| lo[a] > hi[a]) {
                return Err(Error::data(
                    source,
                    n,
                    Some(names[2 * a]),
                    format!(
                        "the box's {}min {} is above its {}max {}",
                        axis_name(a),
                        lo[a],
                        axis_name(a),
                        hi[a]
                    ),
                    "min <= max",
                ));
            }
            let status = match f[6].trim() {
                "in" => BoxStatus::In,
                "out" => BoxStatus::Out,
                "undecided" => BoxStatus::Undecided,
                other => {
                    return Err(Error::data(
                        source,
                        n,
                        Some("status"),
                        format!("`{other}`"),
                        "in, out or undecided",
                    ))
                }
            };
            rows.push(BoxRow { lo, hi, status });
        }
        if rows.is_empty() {
            return Err(Error::data(
                source,
                None,
                None,
                "no boxes",
                "at least one row after the header",
            ));
        }
        Ok(BoxMap {
            source: source.to_string(),
            rows,
        })
    }

    /// The smallest and largest coordinate of the map per axis.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for r in &self.rows {
            for a in 0..3 {
                lo[a] = lo[a].min(r.lo[a]);
                hi[a] = hi[a].max(r.hi[a]);
            }
        }
        (lo, hi)
    }
}

/// The outline colour of `undecided` boxes.
pub const UNDECIDED: RGBColor = RGBColor(200, 120, 30);

/// Draws the slice `s` of `map`: the boxes the plane crosses (a box whose face lies in
/// the plane counts), `in` filled, `undecided` outlined, `out` left blank. Returns the
/// picture's pixels (RGB) and the pixel of each row's centre that is drawn.
#[allow(clippy::type_complexity)]
pub fn render_slice_rgb(
    map: &BoxMap,
    s: Slice,
    (w, h): (u32, u32),
) -> Result<(Vec<u8>, Vec<Option<(i32, i32)>>)> {
    let (lo, hi) = map.bounds();
    if s.value < lo[s.axis] || s.value > hi[s.axis] {
        return Err(Error::option(
            "slice",
            format!("{}={}", axis_name(s.axis), s.value),
            format!(
                "the box map spans {} = {}..{} m",
                axis_name(s.axis),
                fmt_num(lo[s.axis], 6),
                fmt_num(hi[s.axis], 6)
            ),
        ));
    }
    let (ua, va) = match s.axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let err = |e: &dyn std::fmt::Display| Error::Internal(format!("cannot draw the picture: {e}"));
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    let mut centres = vec![None; map.rows.len()];
    crate::plot::register_font();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&BACKGROUND).map_err(|e| err(&e))?;
        let title = format!(
            "{}: boxes at {} = {} m (in filled, undecided outlined, out blank)",
            map.source,
            axis_name(s.axis),
            fmt_num(s.value, 6)
        );
        let (u0, u1, v0, v1) = (lo[ua], hi[ua], lo[va], hi[va]);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, crate::plot::font(16.0))
            .margin(20)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(u0..u1, v0..v1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(crate::plot::font(14.0))
            .axis_desc_style(crate::plot::font(14.0))
            .x_desc(format!("{} (m)", axis_name(ua)))
            .y_desc(format!("{} (m)", axis_name(va)))
            .draw()
            .map_err(|e| err(&e))?;
        let crossing: Vec<usize> = (0..map.rows.len())
            .filter(|&i| {
                let r = &map.rows[i];
                r.lo[s.axis] <= s.value && s.value <= r.hi[s.axis]
            })
            .collect();
        let rect = |r: &BoxRow| [(r.lo[ua], r.lo[va]), (r.hi[ua], r.hi[va])];
        chart
            .draw_series(
                crossing
                    .iter()
                    .filter(|&&i| map.rows[i].status == BoxStatus::In)
                    .map(|&i| Rectangle::new(rect(&map.rows[i]), FEASIBLE.filled())),
            )
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                crossing
                    .iter()
                    .filter(|&&i| map.rows[i].status == BoxStatus::Undecided)
                    .map(|&i| Rectangle::new(rect(&map.rows[i]), UNDECIDED.stroke_width(1))),
            )
            .map_err(|e| err(&e))?;
        for &i in &crossing {
            let r = &map.rows[i];
            let c = (0.5 * (r.lo[ua] + r.hi[ua]), 0.5 * (r.lo[va] + r.hi[va]));
            centres[i] = Some(chart.backend_coord(&c));
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok((buf, centres))
}

/// What a point grid says inside a box map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoxGridComparison {
    /// Grid points inside the map's extent.
    pub points: usize,
    /// Feasible grid points inside an `out` box: each contradicts the proof.
    pub feasible_in_out: Vec<[f64; 3]>,
    /// Infeasible (or unevaluable) grid points inside an `in` box: each contradicts it.
    pub infeasible_in_in: Vec<[f64; 3]>,
    /// Feasible grid points in `undecided` boxes (and in no `out` or `in` box).
    pub feasible_in_undecided: usize,
    /// Grid points in `undecided` boxes (and in no `out` or `in` box).
    pub in_undecided: usize,
}

impl BoxGridComparison {
    /// Whether the grid agrees with the proof: no feasible point in an `out` box and no
    /// infeasible point in an `in` box.
    pub fn passed(&self) -> bool {
        self.feasible_in_out.is_empty() && self.infeasible_in_in.is_empty()
    }
}

/// Checks every point of `grid` against `boxes` (a point on a shared face is in each
/// box it touches).
pub fn compare_grid(boxes: &BoxMap, grid: &VoxelMap) -> BoxGridComparison {
    let mut c = BoxGridComparison::default();
    for (row, &p) in grid.positions.iter().enumerate() {
        let feasible = grid.status[row] == PointStatus::Feasible;
        let mut any = false;
        let (mut in_out, mut in_in, mut in_und) = (false, false, false);
        for b in boxes.rows.iter().filter(|b| b.contains(p)) {
            any = true;
            match b.status {
                BoxStatus::Out => in_out = true,
                BoxStatus::In => in_in = true,
                BoxStatus::Undecided => in_und = true,
            }
        }
        if !any {
            continue;
        }
        c.points += 1;
        if in_out && feasible {
            c.feasible_in_out.push(p);
        }
        if in_in && !feasible {
            c.infeasible_in_in.push(p);
        }
        if in_und && !in_out && !in_in {
            c.in_undecided += 1;
            if feasible {
                c.feasible_in_undecided += 1;
            }
        }
    }
    c
}

/// The slice `s` of `map` as PNG bytes, and the pixel of each drawn row's centre.
#[allow(clippy::type_complexity)]
pub fn render_slice_png(
    map: &BoxMap,
    s: Slice,
    size: (u32, u32),
) -> Result<(Vec<u8>, Vec<Option<(i32, i32)>>)> {
    let (rgb, centres) = render_slice_rgb(map, s, size)?;
    let mut out = Vec::new();
    crate::plot::encode_png(&mut out, &rgb, size)?;
    Ok((out, centres))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> BoxMap {
        // Two layers of two boxes: below z = 0.5 an `in` box left of x = 0 and an
        // `out` box right of it; above, an `undecided` box left and an `in` box right.
        let text = "xmin,xmax,ymin,ymax,zmin,zmax,status,depth,cause,excess\n\
            -1,0,-1,1,0,0.5,in,2,,\n\
            0,1,-1,1,0,0.5,out,2,c +(P1),1e-3\n\
            -1,0,-1,1,0.5,1,undecided,2,,\n\
            0,1,-1,1,0.5,1,in,2,,\n";
        BoxMap::parse("boxes.csv", text).unwrap()
    }

    fn pixel(rgb: &[u8], w: u32, (x, y): (i32, i32)) -> [u8; 3] {
        let i = (y as usize * w as usize + x as usize) * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    #[test]
    fn a_slice_fills_in_boxes_outlines_undecided_and_leaves_out_blank() {
        let m = map();
        let size = (600, 400);
        let below = Slice {
            axis: 2,
            value: 0.25,
        };
        let (rgb, centres) = render_slice_rgb(&m, below, size).unwrap();
        assert_eq!(rgb.len(), 600 * 400 * 3);
        // Only the lower layer is crossed.
        assert!(centres[2].is_none() && centres[3].is_none());
        let (cin, cout) = (centres[0].unwrap(), centres[1].unwrap());
        assert!(cin.0 < cout.0, "the in box is left of the out box");
        let f = [FEASIBLE.0, FEASIBLE.1, FEASIBLE.2];
        let b = [BACKGROUND.0, BACKGROUND.1, BACKGROUND.2];
        assert_eq!(pixel(&rgb, 600, cin), f);
        assert_eq!(pixel(&rgb, 600, cout), b);
        let above = Slice {
            axis: 2,
            value: 0.75,
        };
        let (rgb, centres) = render_slice_rgb(&m, above, size).unwrap();
        let (cund, cin) = (centres[2].unwrap(), centres[3].unwrap());
        assert_eq!(pixel(&rgb, 600, cin), f);
        // An undecided box is outlined: blank inside, its colour on its edge.
        assert_eq!(pixel(&rgb, 600, cund), b);
        let u = [UNDECIDED.0, UNDECIDED.1, UNDECIDED.2];
        let row = cund.1 as usize;
        let edge = (0..600).any(|x| pixel(&rgb, 600, (x, row as i32)) == u);
        assert!(edge, "no undecided outline on the centre row");
        // A plane outside the map is refused.
        let outside = Slice {
            axis: 2,
            value: 1.5,
        };
        assert!(render_slice_rgb(&m, outside, size).is_err());
    }

    #[test]
    fn bad_box_maps_are_refused_naming_the_column() {
        let h = "xmin,xmax,ymin,ymax,zmin,zmax,status,depth,cause,excess\n";
        let e = BoxMap::parse("b.csv", &format!("{h}0,1,0,1,0,1,maybe,1,,\n")).unwrap_err();
        assert!(e.to_string().contains("status"), "{e}");
        let e = BoxMap::parse("b.csv", &format!("{h}1,0,0,1,0,1,in,1,,\n")).unwrap_err();
        assert!(e.to_string().contains("xmin"), "{e}");
        let e = BoxMap::parse("b.csv", &format!("{h}0,1,0,NaN,0,1,in,1,,\n")).unwrap_err();
        assert!(e.to_string().contains("ymax"), "{e}");
        assert!(BoxMap::parse("b.csv", h).is_err());
        assert!(BoxMap::parse("b.csv", "x,y,z\n").is_err());
    }
}
