//! `cdpr-wfw plot`: a picture of a voxel map; the standard set of `analyze --plot`;
//! and `cdpr-wfw export`: the voxel map as a VTK file.

use super::ConfigSource;
use crate::error::{Error, Result};
use crate::export::vtk;
use crate::plot::{
    parse_range, parse_size, write_plot, Coloring, Frame, Kind, PlotInfo, PlotSpec, Section, Slice,
    View, VoxelMap, DEFAULT_SIZE,
};
use std::path::{Path, PathBuf};

/// Options of `plot`, as given on the command line.
#[derive(Debug, Clone, Default)]
pub struct PlotOptions {
    /// The voxel-map CSV.
    pub input: PathBuf,
    /// The picture (`.png` or `.svg`).
    pub output: PathBuf,
    /// `AXIS=VALUE`: draw one grid plane as a heat map.
    pub slice: Option<String>,
    /// A 3D view: `iso`, `front-x`, `back-x`, `front-y` or `back-y`.
    pub view: Option<String>,
    /// `quarter`: cut away the quarter nearest the viewer (3D views).
    pub section: Option<String>,
    /// `max_tension` (default), `feasible` or another numeric column.
    pub color: Option<String>,
    /// The config whose pulleys and tension limits to show.
    pub frame: Option<ConfigSource>,
    /// `WIDTHxHEIGHT` in pixels.
    pub size: Option<String>,
    /// `MIN,MAX` of the colour scale.
    pub range: Option<String>,
}

impl PlotOptions {
    /// Checks the options and turns them into what to draw.
    pub fn spec(&self) -> Result<PlotSpec> {
        let kind = match (&self.slice, &self.view) {
            (Some(_), Some(_)) => {
                return Err(Error::Usage(
                    "--slice and --view: a picture is a slice or a 3D view, give one".into(),
                ))
            }
            (Some(s), None) => Kind::Slice(Slice::parse(s)?),
            (None, Some(v)) => Kind::View(View::parse(v)?),
            (None, None) => Kind::View(View::Iso),
        };
        let section = match &self.section {
            Some(s) => Section::parse(s)?,
            None => Section::Full,
        };
        if section != Section::Full && matches!(kind, Kind::Slice(_)) {
            return Err(Error::Usage(
                "--section: sections are for 3D views; a slice already shows the inside".into(),
            ));
        }
        let frame = match &self.frame {
            Some(src) => Some(load_frame(src)?),
            None => None,
        };
        Ok(PlotSpec {
            kind,
            section,
            coloring: Coloring::parse(self.color.as_deref().unwrap_or("max_tension")),
            frame,
            size: match &self.size {
                Some(s) => parse_size(s)?,
                None => DEFAULT_SIZE,
            },
            range: self.range.as_deref().map(parse_range).transpose()?,
        })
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
    Err(Error::Usage(format!(
        "--frame {}: its robot has {} cables ({}), but {} has {} (t1..t{}): the frame is not the robot of this map",
        frame.source,
        names.len(),
        names.join(", "),
        map.source,
        map.cables,
        map.cables
    )))
}

/// Draws the picture `opts` asks for; returns where things landed.
pub fn plot(opts: &PlotOptions) -> Result<PlotInfo> {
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

/// Writes the standard set of pictures of the voxel map `csv` into `dir` (created if
/// missing) as `STEM-front-x.png` and so on, `STEM` the CSV's file stem. The frame is
/// drawn when `frame` is given. Slices whose plane is not in the grid are skipped
/// with a warning. Returns the files written and the warnings.
pub fn plot_standard_set(
    csv: &Path,
    dir: &Path,
    frame: Option<&ConfigSource>,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    let map = VoxelMap::read_file(csv)?;
    let frame = frame.map(load_frame).transpose()?;
    check_frame(&map, frame.as_ref())?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io("cannot create directory", dir, e))?;
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "wfw".into());
    let mut written = Vec::new();
    let mut warnings = Vec::new();
    for (suffix, kind, section) in standard_set() {
        if let Kind::Slice(s) = kind {
            if map.lattice.plane(s.axis, s.value).is_none() {
                warnings.push(format!(
                    "--plot: the grid has no plane z = {} m; {stem}-{suffix}.png is not drawn",
                    s.value
                ));
                continue;
            }
        }
        let spec = PlotSpec {
            kind,
            section,
            frame: frame.clone(),
            ..PlotSpec::default()
        };
        let path = dir.join(format!("{stem}-{suffix}.png"));
        write_plot(&map, &spec, &path)?;
        written.push(path);
    }
    Ok((written, warnings))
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
    let format = vtk::VtkFormat::of(&opts.vtk)?;
    let map = VoxelMap::read_file(&opts.input)?;
    vtk::write_vtk(&map, format, &opts.vtk)
}
