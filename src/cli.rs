//! Command-line arguments (clap derive). Only the binary sees these types.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Wrench-feasible workspace of cable-driven parallel robots.
#[derive(Debug, Parser)]
#[command(name = "cdpr-wfw", version, about, long_about = None)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compute the wrench-feasible voxel map of the config's grid as CSV.
    Analyze(AnalyzeArgs),
    /// Report kinematics and tensions at one platform position.
    Pose(PoseArgs),
    /// Compare two voxel maps by position: exit 0 within tolerance, 1 regression, 2 unusable input.
    Compare(CompareArgs),
    /// Join the parts of a sharded analysis into the unsharded CSV, byte for byte.
    Merge(MergeArgs),
    /// One summary row per acceleration magnitude along a direction.
    Sweep(SweepArgs),
    /// Draw a voxel map: a 3D view, a quarter section or a slice, as PNG or SVG.
    Plot(PlotArgs),
    /// Write a voxel map as a VTK file (.vti or .vtu) for ParaView.
    Export(ExportArgs),
    /// Fit the config to measured cable lengths; find the effects it lacks.
    Fit(FitArgs),
    /// Fit a DMA series: dynamic modulus and the effects a sinusoid lacks.
    Dma(DmaArgs),
    /// Write simulated measurements from a truth config (with an [effects] table).
    Simulate(SimulateArgs),
    /// Write a simulated DMA series from a truth TOML.
    SimulateDma(SimulateDmaArgs),
}

/// `merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts written by `analyze --shard K/N -o PART` (each with PART.meta.json).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged CSV.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Direction: x, y, z or AX,AY,AZ (normalised).
    #[arg(long, value_parser = parse_direction, allow_hyphen_values = true)]
    pub accel_along: [f64; 3],
    /// Acceleration magnitudes (m/s^2), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub magnitudes: Vec<f64>,
    /// Output CSV (`-` for standard output).
    #[arg(short, long, default_value = "-")]
    pub output: PathBuf,
    /// Worker threads, 1 to 256 (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

fn parse_direction(s: &str) -> Result<[f64; 3], String> {
    match s.to_ascii_lowercase().as_str() {
        "x" => Ok([1.0, 0.0, 0.0]),
        "y" => Ok([0.0, 1.0, 0.0]),
        "z" => Ok([0.0, 0.0, 1.0]),
        _ => parse_triple(s),
    }
}

/// `plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The voxel map (CSV written by analyze).
    pub input: PathBuf,
    /// The picture: .png or .svg.
    #[arg(short, long, value_name = "FILE.png")]
    pub output: PathBuf,
    /// Draw one grid plane as a heat map, e.g. z=0.4 or x=0.1 (m).
    #[arg(long, value_name = "AXIS=VALUE", allow_hyphen_values = true)]
    pub slice: Option<String>,
    /// 3D view: iso, front-x, back-x, front-y or back-y (default iso).
    #[arg(long)]
    pub view: Option<String>,
    /// Cut a 3D view: `quarter` removes the quarter nearest the viewer.
    #[arg(long)]
    pub section: Option<String>,
    /// What colours the voxels: max_tension (default), feasible, or a numeric column.
    #[arg(long, value_name = "COLUMN")]
    pub color: Option<String>,
    /// The robot config: draws its frame and pulleys and states its tension limits.
    #[arg(long, value_name = "CONFIG")]
    pub frame: Option<PathBuf>,
    /// Picture size in pixels (default 1000x800).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Ends of the colour scale (default: the drawn data's smallest and largest value).
    #[arg(long, value_name = "MIN,MAX", allow_hyphen_values = true)]
    pub range: Option<String>,
}

/// `export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The voxel map (CSV written by analyze).
    pub input: PathBuf,
    /// The VTK file: .vti (image data) or .vtu (unstructured grid).
    #[arg(long, value_name = "FILE.vti")]
    pub vtk: PathBuf,
}

/// `fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The declared robot config (TOML).
    pub config: PathBuf,
    /// Measurements: x,y,z[,roll,pitch,yaw][,time],l1..lN[,f1..fN].
    pub measurements: PathBuf,
    /// Write the fitted config here.
    #[arg(short, long, value_name = "FITTED.toml")]
    pub output: Option<PathBuf>,
    /// Write the JSON report here.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
}

/// `dma`.
#[derive(Debug, Args)]
pub struct DmaArgs {
    /// The series: time,force,elongation (s, N, m).
    pub series: PathBuf,
    /// Test frequency (Hz).
    #[arg(long)]
    pub frequency: f64,
    /// Sample length (m).
    #[arg(long)]
    pub sample_length: f64,
    /// Cable diameter (m).
    #[arg(long)]
    pub diameter: f64,
    /// Write the JSON report here.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
}

/// `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The truth: a config with an optional [effects] table.
    pub truth: PathBuf,
    /// Number of poses.
    #[arg(long, default_value_t = 200)]
    pub poses: usize,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length noise, standard deviation (m).
    #[arg(long, default_value_t = 0.0)]
    pub noise_length: f64,
    /// Tension noise, standard deviation (N).
    #[arg(long, default_value_t = 0.0)]
    pub noise_tension: f64,
    /// Leave out the tension columns f1..fN.
    #[arg(long)]
    pub no_tensions: bool,
    /// Output CSV.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `simulate-dma`.
#[derive(Debug, Args)]
pub struct SimulateDmaArgs {
    /// The truth TOML (frequency, sample_length, diameter, complex_modulus, ...).
    pub truth: PathBuf,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Force noise, standard deviation (N).
    #[arg(long, default_value_t = 0.0)]
    pub noise_force: f64,
    /// Elongation noise, standard deviation (m).
    #[arg(long, default_value_t = 0.0)]
    pub noise_elongation: f64,
    /// Output CSV.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The reference voxel map (CSV).
    pub reference: PathBuf,
    /// The new voxel map (CSV).
    pub new: PathBuf,
    /// Absolute tension tolerance (N).
    #[arg(long, default_value_t = cdpr_wfw::compare::DEFAULT_TENSION_TOL)]
    pub tension_tol: f64,
    /// Relative tension tolerance.
    #[arg(long, default_value_t = cdpr_wfw::compare::DEFAULT_REL_TOL)]
    pub rel_tol: f64,
    /// Feasibility flips allowed.
    #[arg(long, default_value_t = cdpr_wfw::compare::DEFAULT_MAX_FLIPS)]
    pub max_flips: usize,
    /// Also write the comparison as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
}

/// Options shared by the commands that read a config.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// The robot and analysis config (TOML).
    pub config: PathBuf,
    /// Override a config key by its dotted path with a TOML value, e.g. grid.step=0.05
    /// (repeatable; arrays of tables by index from 0 or by name: cables.P1.radius=0).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Replace the load cases with this one acceleration (m/s^2).
    #[arg(long, value_name = "AX,AY,AZ", value_parser = parse_triple, allow_hyphen_values = true)]
    pub accel: Option<[f64; 3]>,
    /// Treat a [[cable.dma]] table that disagrees with itself as an error.
    #[arg(long)]
    pub strict: bool,
    /// Tension-distribution method (same as --set solver.method=...).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(
        cdpr_wfw::distribution::SolverMethod::ALL.map(cdpr_wfw::distribution::SolverMethod::name)
    ))]
    pub solver: Option<String>,
}

/// `analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output CSV (`-` for standard output). Without it the CSV goes to standard
    /// output unless that is a terminal, where `-o -` is needed to print it.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write the run's summary as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,
    /// Worker threads, 1 to 256 (default: one per core). The output does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print no summary line (warnings and errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// Optional column groups: `cable` adds commanded lengths l1..lN, elongations
    /// dl1..dlN, axial stiffnesses k1..kN and the smallest platform stiffness
    /// eigenvalue k_min with its direction (elastic tension models only); `margin` adds
    /// the capacity margin of the wrench set and the worst case's tension factor.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub columns: Vec<ColumnGroup>,
    /// Include the geometric term in the platform stiffness.
    #[arg(long)]
    pub geometric_stiffness: bool,
    /// Refine the feasibility boundary: subdivide only cells whose corners disagree,
    /// LEVELS times (down to step / 2^LEVELS), and write every point evaluated.
    #[arg(long, value_name = "LEVELS")]
    pub refine: Option<u32>,
    /// Compute only part K of N of the grid (1 <= K <= N) and write OUT.meta.json for `merge`.
    #[arg(long, value_name = "K/N", value_parser = cdpr_wfw::workspace::Shard::parse)]
    pub shard: Option<cdpr_wfw::workspace::Shard>,
    /// Also draw the standard pictures (front and back along X and Y, quarter
    /// sections, slices at z = 0.2 and 0.4 m) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// Optional CSV column groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ColumnGroup {
    /// Cable-model columns.
    Cable,
    /// Capacity margin and tension factor.
    Margin,
}

/// `pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Platform centre (m).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple, allow_hyphen_values = true)]
    pub at: [f64; 3],
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also print the commanded lengths under the linear and the log model and their
    /// difference (elastic tension models).
    #[arg(long)]
    pub compare_models: bool,
    /// Include the geometric term in the platform stiffness.
    #[arg(long)]
    pub geometric_stiffness: bool,
}

fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    cdpr_wfw::commands::parse_triple(s)
}
