//! `cdpr-wfw plot`: a picture of a voxel map; the standard set of `analyze --plot`;
//! and `cdpr-wfw export`: the voxel map as a VTK file.

use super::ConfigSource;
use crate::error::{Error, Result};
use crate::export::{check_distinct, vtk, CreatedDir, Output, RunPath};
use crate::plot::{
    render, write_plot, Format, Frame, Kind, PlotInfo, PlotSpec, Section, Slice, View, VoxelMap,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `plot`: what to draw ([`PlotSpec`], its frame still to be loaded), from
/// which map, to which picture.
#[derive(Debug, Clone)]
pub struct PlotOptions {
    /// The voxel-map CSV.
    pub input: PathBuf,
    /// The picture (`.png` or `.svg`).
    pub output: PathBuf,
    /// A 3D view or a slice, with its section, colouring, size and colour range; its
    /// `frame` is replaced by the one of `frame` when that is given.
    pub spec: PlotSpec,
    /// The config whose pulleys and tension limits to show.
    pub frame: Option<ConfigSource>,
}

impl PlotOptions {
    /// Checks the options and turns them into what to draw.
    pub fn spec(&self) -> Result<PlotSpec> {
        if self.spec.section != Section::Full && matches!(self.spec.kind, Kind::Slice(_)) {
            return Err(Error::Combination {
                option: "section",
                other: "slice",
                reason: "sections are for 3D views; a slice already shows the inside".into(),
            });
        }
        let mut spec = self.spec.clone();
        if let Some(src) = &self.frame {
            spec.frame = Some(load_frame(src)?);
        }
        Ok(spec)
    }
}

fn load_frame(src: &ConfigSource) -> Result<Frame> {
    let config = src.load()?;
    let name = src
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| src.path.display().to_string());
    Ok(Frame::from_config(&config, &name))
}

/// Refuses a frame of another robot: its cable count differs from the map's `t1..tN`
/// (a 3-cable config drawn over an 8-cable map was accepted).
fn check_frame(map: &VoxelMap, frame: Option<&Frame>) -> Result<()> {
    let Some(frame) = frame else { return Ok(()) };
    if frame.pulleys.len() == map.cables {
        return Ok(());
    }
    let names: Vec<&str> = frame.pulleys.iter().map(|(n, _)| n.as_str()).collect();
    Err(Error::option(
        "frame",
        &frame.source,
        format!(
            "its robot has {} cables ({}), but {} has {} (t1..t{}): the frame is not the robot of this map",
            names.len(),
            names.join(", "),
            map.source,
            map.cables,
            map.cables
        ),
    ))
}

/// Draws the picture `opts` asks for; returns where things landed.
pub fn plot(opts: &PlotOptions) -> Result<PlotInfo> {
    let mut paths = vec![
        RunPath::input("INPUT", &opts.input),
        RunPath::output("output", &opts.output),
    ];
    if let Some(f) = &opts.frame {
        paths.push(RunPath::input_option("frame", &f.path));
    }
    check_distinct(&paths)?;
    let spec = opts.spec()?;
    crate::plot::Format::of(&opts.output)?;
    let map = VoxelMap::read_file(&opts.input)?;
    check_frame(&map, spec.frame.as_ref())?;
    write_plot(&map, &spec, &opts.output)
}

/// The pictures of the standard set, as the paper shows the workspace (its Figures 7
/// to 9): a file-name suffix and what to draw.
pub fn standard_set() -> Vec<(&'static str, Kind, Section)> {
    vec![
        ("front-x", Kind::View(View::FrontX), Section::Full),
        ("back-x", Kind::View(View::BackX), Section::Full),
        ("front-y", Kind::View(View::FrontY), Section::Full),
        ("back-y", Kind::View(View::BackY), Section::Full),
        ("quarter-x", Kind::View(View::FrontX), Section::Quarter),
        ("quarter-y", Kind::View(View::FrontY), Section::Quarter),
        (
            "z0.2",
            Kind::Slice(Slice {
                axis: 2,
                value: 0.2,
            }),
            Section::Full,
        ),
        (
            "z0.4",
            Kind::Slice(Slice {
                axis: 2,
                value: 0.4,
            }),
            Section::Full,
        ),
    ]
}

/// The file names of the standard set for the voxel map `csv` in `dir`:
/// `STEM-front-x.png` and so on, `STEM` the CSV's file stem.
pub fn standard_set_paths(csv: &Path, dir: &Path) -> Vec<PathBuf> {
    let stem = csv_stem(csv);
    standard_set()
        .iter()
        .map(|(suffix, _, _)| dir.join(format!("{stem}-{suffix}.png")))
        .collect()
}

fn csv_stem(csv: &Path) -> String {
    csv.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "wfw".into())
}

/// The standard set of pictures of a run, opened before the run's work: the directory
/// exists (created if missing, removed again if the run fails and leaves it empty)
/// and every picture has its temporary file in it, so an unusable directory fails
/// the run before any output is replaced.
pub struct StandardSet {
    dir: PathBuf,
    created: CreatedDir,
    stem: String,
    /// The voxel map's final path, which the legends name (the pictures are drawn
    /// from its staged temporary file).
    csv: PathBuf,
    frame: Option<Frame>,
    pictures: Vec<(PathBuf, Kind, Section, Output)>,
}

impl StandardSet {
    /// Opens the pictures of the voxel map `csv` in `dir`; the frame is drawn when
    /// `frame` is given.
    pub fn open(csv: &Path, dir: &Path, frame: Option<Frame>) -> Result<StandardSet> {
        let not_a_dir = |what: &str| {
            Error::option(
                "plot",
                dir.display(),
                format!("{what}; expected a directory for the pictures (created if missing)"),
            )
        };
        match std::fs::metadata(dir) {
            Ok(m) if !m.is_dir() => return Err(not_a_dir("exists and is not a directory")),
            _ => {}
        }
        let created = CreatedDir::create(dir).map_err(|e| {
            not_a_dir(&format!(
                "cannot create it ({e}); is a part of the path a file?"
            ))
        })?;
        let mut pictures = Vec::new();
        for ((_, kind, section), path) in
            standard_set().into_iter().zip(standard_set_paths(csv, dir))
        {
            let out = Output::create(&path)?;
            pictures.push((path, kind, section, out));
        }
        Ok(StandardSet {
            dir: dir.to_path_buf(),
            created,
            stem: csv_stem(csv),
            csv: csv.to_path_buf(),
            frame,
            pictures,
        })
    }

    /// The directory the pictures go to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Draws every picture of the voxel map read from `map_csv` (its staged file) into
    /// its output (not committed yet), the legends naming the map's final path. Slices whose plane is not in the grid are skipped with a
    /// warning. Returns the outputs to commit with their paths, the warnings, and a
    /// guard to [`CreatedDir::keep`] once they are committed.
    #[allow(clippy::type_complexity)]
    pub fn draw(self, map_csv: &Path) -> Result<(Vec<(PathBuf, Output)>, Vec<String>, CreatedDir)> {
        let mut map = VoxelMap::read_file(map_csv)?;
        map.source = self.csv.display().to_string();
        check_frame(&map, self.frame.as_ref())?;
        let mut drawn = Vec::new();
        let mut warnings = Vec::new();
        for (path, kind, section, mut out) in self.pictures {
            if let Kind::Slice(s) = kind {
                if map.lattice.plane(s.axis, s.value).is_none() {
                    warnings.push(format!(
                        "the grid has no plane z = {} m; {} is not drawn",
                        s.value,
                        path.file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_else(|| self.stem.clone())
                    ));
                    continue;
                }
            }
            let spec = PlotSpec {
                kind,
                section,
                frame: self.frame.clone(),
                ..PlotSpec::default()
            };
            let (bytes, _) = render(&map, &spec, Format::Png)?;
            out.write_all(&bytes)
                .map_err(|e| Error::io("cannot write", &path, e))?;
            drawn.push((path, out));
        }
        Ok((drawn, warnings, self.created))
    }
}

/// Options of `export`.
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    /// The voxel-map CSV.
    pub input: PathBuf,
    /// The VTK file: `.vti` (image data) or `.vtu` (unstructured grid).
    pub vtk: PathBuf,
}

/// Writes the voxel map as VTK; returns the number of points written.
pub fn export(opts: &ExportOptions) -> Result<usize> {
    check_distinct(&[
        RunPath::input("INPUT", &opts.input),
        RunPath::output("vtk", &opts.vtk),
    ])?;
    let format = vtk::VtkFormat::of(&opts.vtk)?;
    let map = VoxelMap::read_file(&opts.input)?;
    vtk::write_vtk(&map, format, &opts.vtk)
}

/// Options of `plot` for a box map (the CSV of `analyze --certify`).
#[derive(Debug, Clone)]
pub struct BoxPlotOptions {
    /// The box-map CSV.
    pub input: PathBuf,
    /// The picture (`.png`).
    pub output: PathBuf,
    /// The plane to draw.
    pub slice: Slice,
    /// Picture size in pixels.
    pub size: (u32, u32),
}

/// Draws a slice of a box map; returns the number of boxes the plane crosses.
pub fn plot_boxes(opts: &BoxPlotOptions) -> Result<usize> {
    use crate::certify::boxmap::{render_slice_png, BoxMap};
    check_distinct(&[
        RunPath::input("INPUT", &opts.input),
        RunPath::output("output", &opts.output),
    ])?;
    if Format::of(&opts.output)? != Format::Png {
        return Err(Error::option(
            "output",
            opts.output.display(),
            "a box map is drawn as PNG: expected a .png file name",
        ));
    }
    let ok = |v: u32| (crate::plot::SIZE_LIMITS.0..=crate::plot::SIZE_LIMITS.1).contains(&v);
    if !ok(opts.size.0) || !ok(opts.size.1) {
        return Err(Error::option(
            "size",
            format!("{}x{}", opts.size.0, opts.size.1),
            format!(
                "expected each side {} to {} pixels",
                crate::plot::SIZE_LIMITS.0,
                crate::plot::SIZE_LIMITS.1
            ),
        ));
    }
    let map = BoxMap::read_file(&opts.input)?;
    let (bytes, centres) = render_slice_png(&map, opts.slice, opts.size)?;
    let mut out = Output::create(&opts.output)?;
    out.write_all(&bytes)
        .map_err(|e| Error::io("cannot write", &opts.output, e))?;
    out.commit()?;
    Ok(centres.iter().filter(|c| c.is_some()).count())
}
