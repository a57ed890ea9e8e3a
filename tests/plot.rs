//! Pictures and VTK export: decode what was written and check what must be there.

use assert_cmd::Command;
use cdpr_wfw::export::vtk::{vtk_text, VtkFormat};
use cdpr_wfw::plot::color::{
    colormap, normalize, shade, BACKGROUND, FEASIBLE, FRAME, INFEASIBLE, INVALID,
};
use cdpr_wfw::plot::{
    fmt_num, nice_ticks, render_png, render_rgb, render_svg, Coloring, Frame, Kind, PlotInfo,
    PlotSpec, Section, Slice, View, VoxelMap,
};
use std::collections::HashMap;
use std::path::Path;

const HEADER: &str =
    "x,y,z,feasible,status,max_tension,worst_case,t1,t2,min_tension,failed_case,cause,detail";

/// A 3 x 3 x 3 map at 0.1 m: tensions grow with x, y and z; two points infeasible:
/// the top-layer voxel farthest from the `front-x` viewer, (0, 0.2, 0.2), and the
/// centre of the bottom layer, (0.1, 0.1, 0).
fn map_csv() -> String {
    map_csv_with(None)
}

/// [`map_csv`] with the tension of one point replaced.
fn map_csv_with(special: Option<([usize; 3], f64)>) -> String {
    let mut s = format!("{HEADER}\n");
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                let (x, y, z) = (i as f64 * 0.1, j as f64 * 0.1, k as f64 * 0.1);
                let infeasible = (i, j, k) == (0, 2, 2) || (i, j, k) == (1, 1, 0);
                if infeasible {
                    s.push_str(&format!(
                        "{x},{y},{z},false,infeasible,,,,,,x10,tension_max,\"t1 > 4000, by 3 N\"\n"
                    ));
                } else {
                    let t = match special {
                        Some((p, t)) if p == [i, j, k] => t,
                        _ => 100.0 + 1000.0 * x + 300.0 * y + 50.0 * z,
                    };
                    let case = if i == 2 { "x100" } else { "x10" };
                    s.push_str(&format!(
                        "{x},{y},{z},true,feasible,{t},{case},{t},{},{},,,\n",
                        t / 2.0,
                        t / 2.0
                    ));
                }
            }
        }
    }
    s
}

fn map() -> VoxelMap {
    VoxelMap::read("map.csv", map_csv().as_bytes()).unwrap()
}

fn tension(map: &VoxelMap, row: usize) -> f64 {
    map.column("max_tension").unwrap().values[row]
}

fn row_of(map: &VoxelMap, ijk: [usize; 3]) -> usize {
    map.row_at(ijk).unwrap()
}

/// Decodes a PNG into (width, height, RGB bytes).
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    assert_eq!(frame.bit_depth, png::BitDepth::Eight);
    buf.truncate(frame.buffer_size());
    (frame.width, frame.height, buf)
}

fn pixel(img: &(u32, u32, Vec<u8>), (x, y): (i32, i32)) -> (u8, u8, u8) {
    assert!(x >= 0 && y >= 0 && (x as u32) < img.0 && (y as u32) < img.1);
    let k = 3 * (y as usize * img.0 as usize + x as usize);
    (img.2[k], img.2[k + 1], img.2[k + 2])
}

fn rgb(c: plotters::style::RGBColor) -> (u8, u8, u8) {
    (c.0, c.1, c.2)
}

fn spec(kind: Kind) -> PlotSpec {
    PlotSpec {
        kind,
        size: (640, 520),
        ..PlotSpec::default()
    }
}

/// The colour bar's ends are the colour map's ends and the scale is the range of the
/// drawn rows' data (`shown`: every row in a 3D view, the plane's in a slice).
fn check_colorbar(
    map: &VoxelMap,
    img: &(u32, u32, Vec<u8>),
    info: &PlotInfo,
    shown: impl Fn(usize) -> bool,
) {
    let col = map.column("max_tension").unwrap();
    let feasible: Vec<f64> = (0..map.len())
        .filter(|&r| map.feasible(r) && shown(r))
        .map(|r| col.values[r])
        .collect();
    let lo = feasible.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = feasible.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(info.scale, Some((lo, hi)));
    let (bottom, top) = info.colorbar.expect("a colour bar");
    assert_eq!(pixel(img, bottom), rgb(colormap(0.0)));
    assert_eq!(pixel(img, top), rgb(colormap(1.0)));
    assert_ne!(colormap(0.0), colormap(1.0));
}

/// Text is drawn with the embedded font: the legend band has dark pixels.
fn check_text(img: &(u32, u32, Vec<u8>)) {
    let (w, h, _) = *img;
    let mut dark = 0;
    for y in (h - 60)..h {
        for x in 0..w / 2 {
            let p = pixel(img, (x as i32, y as i32));
            if p.0 < 100 && p.1 < 100 && p.2 < 100 {
                dark += 1;
            }
        }
    }
    assert!(dark > 200, "legend text missing: {dark} dark pixels");
}

#[test]
fn slice_cells_have_their_tension_colour_and_infeasible_cells_are_grey() {
    let m = map();
    let (bytes, info) = render_png(
        &m,
        &spec(Kind::Slice(Slice {
            axis: 2,
            value: 0.0,
        })),
    )
    .unwrap();
    let img = decode(&bytes);
    assert_eq!((img.0, img.1), (640, 520));
    let (lo, hi) = info.scale.unwrap();
    let mut checked = 0;
    for r in 0..m.len() {
        let in_plane = m.index[r][2] == 0;
        assert_eq!(info.pixels[r].is_some(), in_plane);
        let Some(px) = info.pixels[r] else { continue };
        let expected = if m.feasible(r) {
            colormap(normalize(tension(&m, r), lo, hi))
        } else {
            INFEASIBLE
        };
        assert_eq!(pixel(&img, px), rgb(expected), "row {r} at {px:?}");
        checked += 1;
    }
    assert_eq!(checked, 9);
    assert_eq!(info.drawn, 8);
    check_colorbar(&m, &img, &info, |r| m.index[r][2] == 0);
    check_text(&img);
}

#[test]
fn slice_along_x_shows_the_y_z_plane() {
    let m = map();
    let (rgb_buf, info) = render_rgb(
        &m,
        &spec(Kind::Slice(Slice {
            axis: 0,
            value: 0.1,
        })),
    )
    .unwrap();
    let img = (640, 520, rgb_buf);
    let (lo, hi) = info.scale.unwrap();
    let centre = row_of(&m, [1, 1, 0]);
    assert_eq!(pixel(&img, info.pixels[centre].unwrap()), rgb(INFEASIBLE));
    let r = row_of(&m, [1, 2, 2]);
    assert_eq!(
        pixel(&img, info.pixels[r].unwrap()),
        rgb(colormap(normalize(tension(&m, r), lo, hi)))
    );
    // A row of the plane x = 0 is not in this slice.
    assert!(info.pixels[row_of(&m, [0, 0, 0])].is_none());
}

#[test]
fn view_top_faces_have_their_tension_colour_and_the_missing_voxel_is_background() {
    let m = map();
    for view in [View::FrontX, View::Iso] {
        let (bytes, info) = render_png(&m, &spec(Kind::View(view))).unwrap();
        let img = decode(&bytes);
        assert_eq!((img.0, img.1), (640, 520));
        let (lo, hi) = info.scale.unwrap();
        assert_eq!(info.drawn, 25);
        for r in 0..m.len() {
            if m.index[r][2] != 2 || !m.feasible(r) {
                continue;
            }
            let expected = shade(colormap(normalize(tension(&m, r), lo, hi)), info.top_shade);
            assert_eq!(
                pixel(&img, info.pixels[r].unwrap()),
                rgb(expected),
                "{view:?}, row {r}"
            );
        }
        let missing = row_of(&m, [0, 2, 2]);
        if view == View::FrontX {
            assert_eq!(pixel(&img, info.pixels[missing].unwrap()), rgb(BACKGROUND));
        }
        check_colorbar(&m, &img, &info, |_| true);
        check_text(&img);
    }
}

#[test]
fn enclosed_voxels_do_not_show_in_any_view() {
    // The centre voxel (0.1, 0.1, 0.1) gets the largest tension: if faces were painted
    // in the wrong order, or faces between voxels were drawn over the outside, its
    // shaded colour would show somewhere.
    let csv = map_csv_with(Some(([1, 1, 1], 9999.0)));
    let m = VoxelMap::read("m.csv", csv.as_bytes()).unwrap();
    let centre = row_of(&m, [1, 1, 1]);
    assert_eq!(tension(&m, centre), 9999.0);
    for view in View::ALL {
        let (rgb_buf, info) = render_rgb(&m, &spec(Kind::View(view))).unwrap();
        assert_eq!(info.scale.unwrap().1, 9999.0);
        let shades: Vec<(u8, u8, u8)> = [0.82, 0.66, 0.5]
            .iter()
            .map(|&f| rgb(shade(colormap(1.0), f)))
            .collect();
        let found = rgb_buf
            .chunks(3)
            .any(|p| shades.contains(&(p[0], p[1], p[2])));
        assert!(!found, "{view:?}: the enclosed voxel shows");
    }
}

#[test]
fn only_outer_faces_towards_the_viewer_are_painted() {
    // A full 3 x 3 x 3 block shows 3 faces of 9 voxel faces each, whatever the view.
    let csv = map_csv()
        .lines()
        .map(|l| {
            if l.contains("infeasible") {
                let f: Vec<&str> = l.split(',').collect();
                format!(
                    "{},{},{},true,feasible,50,x10,50,25,25,,,\n",
                    f[0], f[1], f[2]
                )
            } else {
                format!("{l}\n")
            }
        })
        .collect::<String>();
    let m = VoxelMap::read("full.csv", csv.as_bytes()).unwrap();
    assert_eq!(m.feasible_count(), 27);
    for view in View::ALL {
        let info = render_rgb(&m, &spec(Kind::View(view))).unwrap().1;
        assert_eq!((info.drawn, info.faces), (27, 27), "{view:?}");
    }
}

#[test]
fn quarter_section_removes_the_quarter_facing_the_viewer() {
    let m = map();
    let full = render_rgb(&m, &spec(Kind::View(View::FrontX))).unwrap().1;
    let cut_spec = PlotSpec {
        section: Section::Quarter,
        ..spec(Kind::View(View::FrontX))
    };
    let (rgb_buf, cut) = render_rgb(&m, &cut_spec).unwrap();
    // front-x looks from +X and -Y: the column x = 0.2, y = 0 (3 voxels) goes.
    assert_eq!(cut.drawn, full.drawn - 3);
    let gone = row_of(&m, [2, 0, 2]);
    assert!(cut.colors[gone].is_none());
    let img = (640, 520, rgb_buf);
    let (lo, hi) = cut.scale.unwrap();
    let own = shade(
        colormap(normalize(tension(&m, gone), lo, hi)),
        cut.top_shade,
    );
    assert_ne!(pixel(&img, cut.pixels[gone].unwrap()), rgb(own));
}

#[test]
fn few_colour_pictures_are_written_with_a_palette_and_the_same_pixels() {
    let m = map();
    let s = PlotSpec {
        coloring: Coloring::Feasible,
        ..spec(Kind::Slice(Slice {
            axis: 2,
            value: 0.2,
        }))
    };
    let (bytes, _) = render_png(&m, &s).unwrap();
    let info = png::Decoder::new(std::io::Cursor::new(&bytes[..]))
        .read_info()
        .unwrap()
        .info()
        .color_type;
    assert_eq!(info, png::ColorType::Indexed);
    let (rgb_buf, _) = render_rgb(&m, &s).unwrap();
    assert_eq!(decode(&bytes).2, rgb_buf);
    // Many colours: RGB, the same pixels.
    let s = spec(Kind::View(View::Iso));
    let (bytes, _) = render_png(&m, &s).unwrap();
    assert_eq!(decode(&bytes).2, render_rgb(&m, &s).unwrap().0);
}

#[test]
fn feasible_colouring_and_frame() {
    let m = map();
    let frame = cdpr_wfw::plot::Frame {
        pulleys: vec![
            ("P1".into(), [-0.5, -0.5, 0.9]),
            ("P2".into(), [0.7, 0.7, -0.1]),
        ],
        limits: (0.0, 4000.0),
        source: "robot.toml".into(),
    };
    let s = PlotSpec {
        coloring: Coloring::Feasible,
        frame: Some(frame),
        ..spec(Kind::View(View::FrontX))
    };
    let (rgb_buf, info) = render_rgb(&m, &s).unwrap();
    let img = (640, 520, rgb_buf);
    assert!(info.colorbar.is_none());
    let r = row_of(&m, [2, 0, 2]);
    assert_eq!(
        pixel(&img, info.pixels[r].unwrap()),
        rgb(shade(FEASIBLE, info.top_shade))
    );
    let (svg, _) = render_svg(&m, &s).unwrap();
    let texts = svg_texts(&svg);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("tension limits 0 to 4000 N")),
        "{texts:?}"
    );
    assert!(
        texts.contains(&"P1".to_string()),
        "pulley labels: {texts:?}"
    );
}

/// The text elements of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            Some(body.trim().to_string())
        })
        .collect()
}

#[test]
fn svg_states_the_scale_ends_and_what_is_shown() {
    let m = map();
    let (svg, info) = render_svg(&m, &spec(Kind::View(View::BackX))).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..50.min(svg.len())]);
    let (lo, hi) = info.scale.unwrap();
    let texts = svg_texts(&svg);
    let has = |needle: &str| texts.iter().any(|t| t.contains(needle));
    assert_eq!(
        (fmt_num(lo, 4), fmt_num(hi, 4)),
        ("100".into(), "370".into())
    );
    assert!(has("max_tension, 100 to 370 N"), "the ends: {texts:?}");
    assert!(texts.contains(&"max_tension (N)".to_string()));
    assert!(has("x10 (16), x100 (9)"), "load cases: {texts:?}");
    assert!(has("25 of 27 points feasible"));
}

#[test]
fn a_100_mm_and_a_10_mm_grid_both_render() {
    // A dense 31 x 31 x 11 map at 10 mm: no outlines, still every top face its colour.
    let mut s = format!("{HEADER}\n");
    for k in 0..11 {
        for j in 0..31 {
            for i in 0..31 {
                let (x, y, z) = (i as f64 * 0.01, j as f64 * 0.01, k as f64 * 0.01);
                let t = 10.0 + 100.0 * x + 50.0 * y;
                s.push_str(&format!("{x},{y},{z},true,feasible,{t},a,{t},{t},{t},,,\n"));
            }
        }
    }
    let m = VoxelMap::read("dense.csv", s.as_bytes()).unwrap();
    assert_eq!(m.lattice.counts, [31, 31, 11]);
    assert!((m.lattice.step[0] - 0.01).abs() < 1e-12);
    let (rgb_buf, info) = render_rgb(&m, &spec(Kind::View(View::FrontY))).unwrap();
    let img = (640, 520, rgb_buf);
    let (lo, hi) = info.scale.unwrap();
    let r = row_of(&m, [15, 15, 10]);
    assert_eq!(
        pixel(&img, info.pixels[r].unwrap()),
        rgb(shade(
            colormap(normalize(tension(&m, r), lo, hi)),
            info.top_shade
        ))
    );
}

// --- Readable pictures: axes, round ticks, the plane's range, status swatches ---

/// Whether `v` is 1, 2 or 5 times a power of ten (to print precision).
fn is_round(v: f64) -> bool {
    let e = v.abs().log10().floor() as i32;
    let m = v.abs() / 10f64.powi(e);
    [1.0, 2.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9)
}

/// Round ticks: evenly spaced by a round step, each a multiple of it, within `[lo, hi]`.
fn check_round_ticks(t: &[f64], lo: f64, hi: f64) {
    assert!(t.len() >= 2, "{t:?}");
    let d = t[1] - t[0];
    assert!(is_round(d), "step {d} of {t:?}");
    for (k, &v) in t.iter().enumerate() {
        assert!((lo..=hi).contains(&v), "{v} outside {lo}..{hi}");
        assert!(
            (v / d - (v / d).round()).abs() < 1e-6,
            "{v} not a multiple of {d}"
        );
        assert!(
            (v - t[0] - k as f64 * d).abs() < 1e-9 * d.max(1.0),
            "{t:?} uneven"
        );
    }
}

#[test]
fn colour_bar_ticks_are_round_numbers_within_the_range() {
    // The largest tension 3955.0123 made the old ticks odd fractions (100 ... 3955).
    let m = VoxelMap::read(
        "m.csv",
        map_csv_with(Some(([2, 2, 2], 3955.0123))).as_bytes(),
    )
    .unwrap();
    let (svg, info) = render_svg(&m, &spec(Kind::View(View::Iso))).unwrap();
    let (lo, hi) = info.scale.unwrap();
    assert_eq!((lo, hi), (100.0, 3955.0123));
    assert!(info.bar_ticks.len() >= 3, "{:?}", info.bar_ticks);
    check_round_ticks(&info.bar_ticks, lo, hi);
    let texts = svg_texts(&svg);
    for &t in &info.bar_ticks {
        assert!(texts.contains(&fmt_num(t, 6)), "{t} labelled: {texts:?}");
    }
    assert!(!texts.contains(&"3955".to_string()), "{texts:?}");
}

#[test]
fn nice_ticks_are_round_and_inside_the_range() {
    assert_eq!(nice_ticks(36.06, 3955.0, 5), [1000.0, 2000.0, 3000.0]);
    assert_eq!(nice_ticks(0.0, 1.0, 6), [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
    assert_eq!(
        nice_ticks(-0.3, 0.3, 7),
        [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
    );
    assert_eq!(nice_ticks(0.05, 0.884, 4), [0.2, 0.4, 0.6, 0.8]);
    assert_eq!(nice_ticks(5.0, 5.0, 4), [5.0]);
    assert!(nice_ticks(f64::NAN, 1.0, 4).is_empty());
    for (lo, hi) in [
        (1e-7, 3e-7),
        (-2500.0, 17.0),
        (0.1, 0.7),
        (12345.0, 12399.0),
    ] {
        for most in 2..12 {
            let t = nice_ticks(lo, hi, most);
            check_round_ticks(&t, lo, hi);
            assert!(t.len() <= most.max(3), "{lo} {hi} {most}: {t:?}");
        }
    }
}

#[test]
fn views_have_axes_with_ticks_and_labels_in_metres() {
    let m = map();
    for view in View::ALL {
        let (svg, info) = render_svg(&m, &spec(Kind::View(view))).unwrap();
        let texts = svg_texts(&svg);
        for (a, name) in ["x (m)", "y (m)", "z (m)"].iter().enumerate() {
            assert!(texts.contains(&name.to_string()), "{view:?}: {texts:?}");
            // Within the voxels' box, -0.05 to 0.25 m on every axis.
            check_round_ticks(&info.axis_ticks[a], -0.05, 0.25);
            for &t in &info.axis_ticks[a] {
                assert!(texts.contains(&fmt_num(t, 6)), "{view:?}: {t} in {texts:?}");
            }
        }
    }
    // At the default size with a frame of about a metre: at least three ticks an axis,
    // 0.5 m apart or closer.
    let frame = Frame {
        pulleys: vec![
            ("P1".into(), [-0.5, -0.5, 0.9]),
            ("P2".into(), [0.5, 0.5, 0.0]),
        ],
        limits: (0.0, 4000.0),
        source: "robot.toml".into(),
    };
    let big = PlotSpec {
        frame: Some(frame),
        size: cdpr_wfw::plot::DEFAULT_SIZE,
        ..spec(Kind::View(View::FrontX))
    };
    let info = render_rgb(&m, &big).unwrap().1;
    for (a, t) in info.axis_ticks.iter().enumerate() {
        assert!(
            t.len() >= 3 && t[1] - t[0] <= 0.5 + 1e-12,
            "axis {a}: {t:?}"
        );
    }
}

#[test]
fn front_frame_edges_and_pulley_labels_are_drawn_over_the_voxels() {
    let m = map();
    let frame = Frame {
        pulleys: vec![
            ("P1".into(), [-0.5, -0.5, 0.9]),
            ("P2".into(), [0.7, 0.7, -0.1]),
            // In front of the voxels as seen from +X, -Y: its label must move off them.
            ("P3".into(), [0.3, -0.1, 0.15]),
        ],
        limits: (0.0, 4000.0),
        source: "robot.toml".into(),
    };
    let s = PlotSpec {
        frame: Some(frame),
        ..spec(Kind::View(View::FrontX))
    };
    let (svg, info) = render_svg(&m, &s).unwrap();
    let vb = info.voxel_box.unwrap();
    assert_eq!(info.labels.len(), 3);
    for (name, b) in &info.labels {
        let apart =
            b.1 .0 <= vb.0 .0 || vb.1 .0 <= b.0 .0 || b.1 .1 <= vb.0 .1 || vb.1 .1 <= b.0 .1;
        assert!(apart, "{name} at {b:?} overlaps the voxels at {vb:?}");
    }
    // Its marker lies over the voxels: the label says it is in front of them.
    let names: Vec<&str> = info.labels.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["P1", "P2", "P3 (in front)"]);
    // The SVG lists elements in drawing order: frame-coloured lines after the last voxel face.
    let frame_stroke = format!("stroke=\"#{:02X}{:02X}{:02X}\"", FRAME.0, FRAME.1, FRAME.2);
    let last_face = svg.rfind("<polygon").unwrap();
    let after = &svg[last_face..];
    assert!(
        after.matches(&frame_stroke).count() >= 3,
        "front frame edges drawn after the voxels"
    );
    let p3 = svg.rfind("P3").expect("the label P3");
    assert!(p3 > last_face, "labels drawn over the voxels");
}

#[test]
fn slice_colour_range_is_the_planes_range() {
    let m = map();
    let col = m.column("max_tension").unwrap();
    let whole = m.feasible_range(col).unwrap();
    for z in [0.0, 0.1, 0.2] {
        let (svg, info) = render_svg(&m, &spec(Kind::Slice(Slice { axis: 2, value: z }))).unwrap();
        let k = (z / 0.1_f64).round() as usize;
        let plane: Vec<f64> = (0..m.len())
            .filter(|&r| m.index[r][2] == k && m.feasible(r))
            .map(|r| col.values[r])
            .collect();
        let lo = plane.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = plane.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(info.scale, Some((lo, hi)), "z = {z}");
        assert_ne!(
            info.scale,
            Some(whole),
            "z = {z}: the plane's range, not the map's"
        );
        let texts = svg_texts(&svg);
        let ends = format!("{} to {} N over the plane", fmt_num(lo, 4), fmt_num(hi, 4));
        assert!(texts.iter().any(|t| t.contains(&ends)), "{ends}: {texts:?}");
    }
    // An explicit --range still wins.
    let s = PlotSpec {
        range: Some((0.0, 5000.0)),
        ..spec(Kind::Slice(Slice {
            axis: 2,
            value: 0.0,
        }))
    };
    assert_eq!(render_rgb(&m, &s).unwrap().1.scale, Some((0.0, 5000.0)));
}

#[test]
fn infeasible_slice_cells_are_grey_with_a_legend_swatch() {
    // One more row status: (0.2, 0.2, 0) could not be evaluated.
    let csv: String = map_csv()
        .lines()
        .map(|l| {
            if l.starts_with("0.2,0.2,0,") {
                "0.2,0.2,0,false,invalid_pose,,,,,,,degenerate,\"cable 1 has zero length\"\n"
                    .to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let m = VoxelMap::read("m.csv", csv.as_bytes()).unwrap();
    let s = spec(Kind::Slice(Slice {
        axis: 2,
        value: 0.0,
    }));
    let (bytes, info) = render_png(&m, &s).unwrap();
    let img = decode(&bytes);
    let infeasible = row_of(&m, [1, 1, 0]);
    let invalid = row_of(&m, [2, 2, 0]);
    assert_eq!(
        pixel(&img, info.pixels[infeasible].unwrap()),
        rgb(INFEASIBLE)
    );
    assert_eq!(pixel(&img, info.pixels[invalid].unwrap()), rgb(INVALID));
    for c in [INFEASIBLE, INVALID] {
        assert_ne!(c, BACKGROUND);
        assert!((0..=10).all(|t| colormap(t as f64 / 10.0) != c));
    }
    let texts = svg_texts(&render_svg(&m, &s).unwrap().0);
    assert!(texts.contains(&"infeasible".to_string()), "{texts:?}");
    assert!(texts.contains(&"not evaluated".to_string()), "{texts:?}");
    assert!(texts.iter().any(|t| t.contains("infeasible cells grey")));
    // A plane with no such point has no "not evaluated" swatch.
    let texts = svg_texts(
        &render_svg(
            &m,
            &spec(Kind::Slice(Slice {
                axis: 2,
                value: 0.1,
            })),
        )
        .unwrap()
        .0,
    );
    assert!(!texts.contains(&"not evaluated".to_string()), "{texts:?}");
}

#[test]
fn the_title_names_the_load_case() {
    let m = map();
    let info = render_rgb(&m, &spec(Kind::View(View::Iso))).unwrap().1;
    assert!(
        info.title.contains("worst of load cases x10 and x100"),
        "{}",
        info.title
    );
    let one: String = map_csv().replace(",x100,", ",x10,");
    let m = VoxelMap::read("m.csv", one.as_bytes()).unwrap();
    let (svg, info) = render_svg(
        &m,
        &spec(Kind::Slice(Slice {
            axis: 2,
            value: 0.1,
        })),
    )
    .unwrap();
    assert!(
        info.title
            .starts_with("max_tension (N), load case x10, slice z = 0.1 m"),
        "{}",
        info.title
    );
    assert!(svg_texts(&svg).contains(&info.title));
}

/// A refined map as `analyze --refine 1` writes it: a 3 x 3 grid at 0.4 m in the plane
/// z = 0 and the cell [0.4, 0.8]^2 subdivided at 0.2 m. Tension 100 + 1000 x + 100 y.
fn refined_csv() -> String {
    let mut points: Vec<[f64; 2]> = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            points.push([0.4 * i as f64, 0.4 * j as f64]);
        }
    }
    for [x, y] in [[0.6, 0.4], [0.4, 0.6], [0.6, 0.6], [0.8, 0.6], [0.6, 0.8]] {
        points.push([x, y]);
    }
    points.sort_by(|a, b| (a[1], a[0]).partial_cmp(&(b[1], b[0])).unwrap());
    let mut s = format!("{HEADER}\n");
    for [x, y] in points {
        let t = 100.0 + 1000.0 * x + 100.0 * y;
        s.push_str(&format!("{x},{y},0,true,feasible,{t},a,{t},0,0,,,\n"));
    }
    s
}

#[test]
fn refined_cells_are_drawn_at_their_own_size() {
    let m = VoxelMap::read("refined.csv", refined_csv().as_bytes()).unwrap();
    assert!((m.lattice.step[0] - 0.2).abs() < 1e-12);
    assert_eq!(m.lattice.counts, [5, 5, 1]);
    let cells = m
        .own_cells()
        .expect("a refined map has cells of several sizes");
    let size = |r: usize| cells[r][0][1] - cells[r][0][0];
    let coarse = row_of(&m, [0, 0, 0]);
    let fine = row_of(&m, [3, 3, 0]);
    assert!((size(coarse) - 0.4).abs() < 1e-12 && (size(fine) - 0.2).abs() < 1e-12);
    // The coarse point (0.8, 0.4) is a corner of the subdivided cell: still 0.4 m.
    assert!((size(row_of(&m, [4, 2, 0])) - 0.4).abs() < 1e-12);
    assert!(map().own_cells().is_none(), "a full grid has one size");

    let (bytes, info) = render_png(
        &m,
        &spec(Kind::Slice(Slice {
            axis: 2,
            value: 0.0,
        })),
    )
    .unwrap();
    let img = decode(&bytes);
    let (lo, hi) = info.scale.unwrap();
    let colour = |r: usize| rgb(colormap(normalize(tension(&m, r), lo, hi)));
    // Pixels from metres, by the cell centres of (0, 0) and (0.8, 0.8).
    let (a, b) = (
        info.pixels[coarse].unwrap(),
        info.pixels[row_of(&m, [4, 4, 0])].unwrap(),
    );
    let px = |x: f64, y: f64| {
        (
            a.0 + ((b.0 - a.0) as f64 * x / 0.8).round() as i32,
            a.1 + ((b.1 - a.1) as f64 * y / 0.8).round() as i32,
        )
    };
    // The coarse point fills 0.2 m around it (the finest step's cell would be 0.1 m).
    assert_eq!(pixel(&img, px(0.15, 0.15)), colour(coarse));
    assert_eq!(pixel(&img, px(0.0, 0.55)), colour(row_of(&m, [0, 2, 0])));
    // Inside the subdivided cell each fine point fills 0.1 m around it.
    assert_eq!(pixel(&img, px(0.6, 0.6)), colour(fine));
    assert_eq!(pixel(&img, px(0.68, 0.68)), colour(fine));
    assert_eq!(pixel(&img, px(0.6, 0.72)), colour(row_of(&m, [3, 4, 0])));
    assert_eq!(pixel(&img, px(0.45, 0.45)), colour(row_of(&m, [2, 2, 0])));
    assert_eq!(pixel(&img, px(0.52, 0.45)), colour(row_of(&m, [3, 2, 0])));

    let texts = svg_texts(
        &render_svg(
            &m,
            &spec(Kind::Slice(Slice {
                axis: 2,
                value: 0.0,
            })),
        )
        .unwrap()
        .0,
    );
    assert!(
        texts
            .iter()
            .any(|t| t.contains("14 points feasible; refined, steps 0.4 to 0.2 m")),
        "{texts:?}"
    );

    // A 3D view: each voxel's top face shows its colour at its own cell's centre.
    for view in [View::Iso, View::FrontX, View::BackY] {
        let (rgb_buf, info) = render_rgb(&m, &spec(Kind::View(view))).unwrap();
        let img = (640, 520, rgb_buf);
        assert_eq!(info.drawn, m.len());
        for r in 0..m.len() {
            let expected = shade(colormap(normalize(tension(&m, r), lo, hi)), info.top_shade);
            assert_eq!(
                pixel(&img, info.pixels[r].unwrap()),
                rgb(expected),
                "{view:?} row {r}"
            );
        }
    }
}

// --- VTK ---

/// The arrays of an ASCII VTK XML file: name -> values.
fn parse_vtk(text: &str) -> HashMap<String, Vec<f64>> {
    let mut arrays = HashMap::new();
    let mut rest = text;
    while let Some(start) = rest.find("<DataArray ") {
        let open_end = start + rest[start..].find('>').unwrap();
        let tag = &rest[start..open_end];
        let name_at = tag.find("Name=\"").unwrap() + 6;
        let name = &tag[name_at..name_at + tag[name_at..].find('"').unwrap()];
        assert!(tag.contains("format=\"ascii\""));
        let close = open_end + rest[open_end..].find("</DataArray>").unwrap();
        let values: Vec<f64> = rest[open_end + 1..close]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        arrays.insert(name.to_string(), values);
        rest = &rest[close..];
    }
    arrays
}

#[test]
fn vti_holds_every_numeric_column_at_its_lattice_point() {
    let m = map();
    let text = vtk_text(&m, VtkFormat::ImageData).unwrap();
    assert!(text.contains(
        "<ImageData WholeExtent=\"0 2 0 2 0 2\" Origin=\"0 0 0\" Spacing=\"0.1 0.1 0.1\""
    ));
    assert!(!text.to_ascii_lowercase().contains("nan"));
    let a = parse_vtk(&text);
    for name in [
        "feasible",
        "status",
        "worst_case",
        "max_tension",
        "t1",
        "t2",
        "min_tension",
    ] {
        assert_eq!(a[name].len(), 27, "{name}");
    }
    assert!(!a.contains_key("present"), "every lattice point has a row");
    assert!(!a.contains_key("cause"), "text columns are not point data");
    for r in 0..m.len() {
        let [i, j, k] = m.index[r];
        let p = i + 3 * (j + 3 * k);
        assert_eq!(a["feasible"][p], if m.feasible(r) { 1.0 } else { 0.0 });
        for col in &m.columns {
            let v = col.values[r];
            let expected = if v.is_finite() { v } else { 0.0 };
            assert_eq!(a[&col.name][p], expected, "{} at row {r}", col.name);
        }
        assert_eq!(a["status"][p], if m.feasible(r) { 0.0 } else { 1.0 });
    }
    // The CSV's own numbers, read again without the library.
    for line in map_csv().lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let ijk: Vec<usize> = f[..3]
            .iter()
            .map(|v| (v.parse::<f64>().unwrap() / 0.1).round() as usize)
            .collect();
        let p = ijk[0] + 3 * (ijk[1] + 3 * ijk[2]);
        if f[3] == "true" {
            assert_eq!(a["max_tension"][p], f[5].parse::<f64>().unwrap());
            assert_eq!(a["t2"][p], f[8].parse::<f64>().unwrap());
        }
    }
}

#[test]
fn vti_spacing_is_the_grid_step_not_its_round_off() {
    // Coordinates as `analyze` writes them, -0.3 + k 0.1: the smallest gap between
    // them is 0.09999999999999998.
    let mut s = format!("{HEADER}\n");
    for k in 0..3 {
        for j in 0..7 {
            for i in 0..7 {
                let (x, y, z) = (
                    -0.3 + i as f64 * 0.1,
                    -0.3 + j as f64 * 0.1,
                    0.1 + k as f64 * 0.05,
                );
                s.push_str(&format!("{x},{y},{z},true,feasible,5,a,5,0,0,,,\n"));
            }
        }
    }
    assert!(s.contains("-0.19999999999999998,"));
    let m = VoxelMap::read("m.csv", s.as_bytes()).unwrap();
    assert_ne!(m.lattice.step[0], 0.1);
    let text = vtk_text(&m, VtkFormat::ImageData).unwrap();
    assert!(
        text.contains("Origin=\"-0.3 -0.3 0.1\" Spacing=\"0.1 0.1 0.05\""),
        "{}",
        text.lines().find(|l| l.contains("Spacing")).unwrap_or("")
    );
}

#[test]
fn vtu_holds_one_point_per_row_and_masks_for_gaps() {
    // Drop one row: the .vti marks the gap with `present`, the .vtu has 26 points.
    let csv: String = map_csv()
        .lines()
        .filter(|l| !l.starts_with("0.2,0.2,0.2,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let m = VoxelMap::read("gap.csv", csv.as_bytes()).unwrap();
    let vtu = parse_vtk(&vtk_text(&m, VtkFormat::UnstructuredGrid).unwrap());
    assert_eq!(vtu["Points"].len(), 3 * 26);
    assert_eq!(vtu["types"], vec![1.0; 26]);
    for r in 0..m.len() {
        assert_eq!(&vtu["Points"][3 * r..3 * r + 3], &m.positions[r]);
        let v = m.column("max_tension").unwrap().values[r];
        assert_eq!(vtu["max_tension"][r], if v.is_finite() { v } else { 0.0 });
    }
    let vti = parse_vtk(&vtk_text(&m, VtkFormat::ImageData).unwrap());
    assert_eq!(vti["present"].iter().filter(|&&p| p == 0.0).count(), 1);
    assert_eq!(vti["present"][26], 0.0);
    assert_eq!(vti["status"][26], -1.0);
}

// --- The command line ---

fn bin() -> Command {
    Command::cargo_bin("cdpr-wfw").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn plot_and_export_commands_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = write(dir.path(), "wfw.csv", &map_csv());
    let png_path = dir.path().join("z.png");
    bin()
        .args([
            "plot",
            csv.to_str().unwrap(),
            "-o",
            png_path.to_str().unwrap(),
        ])
        .args(["--slice", "z=0.1", "--size", "700x500"])
        .assert()
        .success();
    let img = decode(&std::fs::read(&png_path).unwrap());
    assert_eq!((img.0, img.1), (700, 500));
    let svg_path = dir.path().join("v.svg");
    bin()
        .args([
            "plot",
            csv.to_str().unwrap(),
            "-o",
            svg_path.to_str().unwrap(),
        ])
        .args(["--view", "back-y", "--section", "quarter", "--color", "t2"])
        .assert()
        .success();
    assert!(std::fs::read_to_string(&svg_path)
        .unwrap()
        .contains("t2 (N)"));
    let vti = dir.path().join("wfw.vti");
    bin()
        .args([
            "export",
            csv.to_str().unwrap(),
            "--vtk",
            vti.to_str().unwrap(),
        ])
        .assert()
        .success();
    assert_eq!(
        parse_vtk(&std::fs::read_to_string(&vti).unwrap())["t1"].len(),
        27
    );
}

#[test]
fn bad_input_is_exit_2_with_a_clear_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = write(dir.path(), "wfw.csv", &map_csv());
    let empty = write(dir.path(), "empty.csv", "");
    let header_only = write(dir.path(), "header.csv", &format!("{HEADER}\n"));
    let out = dir.path().join("out.png");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![csv.to_str().unwrap(), "-o", o, "--slice", "z"],
            "--slice \"z\": no `=`",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--slice", "w=0.1"],
            "unknown axis",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--slice", "z=abc"],
            "not a finite number",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--slice", "z=0.55"],
            "no grid plane there",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--color", "nope"],
            "no numeric column `nope`",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--view", "top"],
            "unknown view",
        ),
        (
            vec![
                csv.to_str().unwrap(),
                "-o",
                o,
                "--slice",
                "z=0.1",
                "--view",
                "iso",
            ],
            "give one",
        ),
        (
            vec![
                csv.to_str().unwrap(),
                "-o",
                o,
                "--slice",
                "z=0.1",
                "--section",
                "quarter",
            ],
            "sections are for 3D views",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", "out.gif"],
            "expected a .png or .svg",
        ),
        (
            vec![csv.to_str().unwrap(), "-o", o, "--size", "10x10"],
            "--size",
        ),
        (vec![empty.to_str().unwrap(), "-o", o], "no header line"),
        (vec![header_only.to_str().unwrap(), "-o", o], "no rows"),
        (vec!["no-such.csv", "-o", o], "cannot read no-such.csv"),
    ];
    for (args, message) in cases {
        let result = bin().arg("plot").args(&args).output().unwrap();
        assert_eq!(
            result.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr_of(&result)
        );
        let err = stderr_of(&result);
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    let result = bin()
        .args(["export", empty.to_str().unwrap(), "--vtk"])
        .arg(dir.path().join("e.vti"))
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(stderr_of(&result).contains("no header line"));
    let sparse = write(
        dir.path(),
        "sparse.csv",
        &format!("{HEADER}\n0,0,0,true,feasible,1,a,1,1,1,,,\n0.001,0,0,true,feasible,1,a,1,1,1,,,\n9,0,0,true,feasible,1,a,1,1,1,,,\n"),
    );
    let result = bin()
        .args(["export", sparse.to_str().unwrap(), "--vtk"])
        .arg(dir.path().join("s.vti"))
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(
        stderr_of(&result).contains("write a .vtu"),
        "{}",
        stderr_of(&result)
    );
    bin()
        .args(["export", sparse.to_str().unwrap(), "--vtk"])
        .arg(dir.path().join("s.vtu"))
        .assert()
        .success();
    let result = bin()
        .args(["export", csv.to_str().unwrap(), "--vtk", "out.vtk"])
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(stderr_of(&result).contains("expected a .vti or .vtu"));
}

#[test]
fn analyze_plot_writes_the_standard_set() {
    let dir = tempfile::tempdir().unwrap();
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml");
    let csv = dir.path().join("wfw.csv");
    let pics = dir.path().join("pictures");
    bin()
        .arg("analyze")
        .arg(&config)
        .args(["--accel", "100,0,0", "--quiet", "-o"])
        .arg(&csv)
        .arg("--plot")
        .arg(&pics)
        .assert()
        .success();
    for suffix in [
        "front-x",
        "back-x",
        "front-y",
        "back-y",
        "quarter-x",
        "quarter-y",
        "z0.2",
        "z0.4",
    ] {
        let p = pics.join(format!("wfw-{suffix}.png"));
        let img = decode(&std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())));
        assert_eq!((img.0, img.1), (1000, 800));
    }
    let result = bin()
        .arg("analyze")
        .arg(&config)
        .args(["-o", "-", "--plot"])
        .arg(&pics)
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(stderr_of(&result).contains("--plot needs the voxel map in a file"));
    assert!(result.stdout.is_empty());
}
