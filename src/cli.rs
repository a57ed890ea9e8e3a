//! Command-line arguments (clap derive) and the parsing of their values into the
//! library's types. Only the binary sees these; the library never parses a flag.

use cdpr_wfw::distribution::SolverMethod;
use cdpr_wfw::plot::{Coloring, Section, Slice, View, SIZE_LIMITS};
use cdpr_wfw::workspace::Shard;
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
    /// Compare two voxel maps by position: exit 0 within tolerance, 1 regression, 2 unusable input;
    /// or a box map (analyze --certify) with a grid: exit 1 if a grid point contradicts a box.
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
    #[command(after_help = FIT_EFFECTS_HELP)]
    Fit(FitArgs),
    /// Fit a DMA series: dynamic modulus and the effects a sinusoid lacks.
    Dma(DmaArgs),
    /// Write simulated measurements from a truth config (with an [effects] table).
    Simulate(SimulateArgs),
    /// Write a simulated DMA series from a truth TOML.
    SimulateDma(SimulateDmaArgs),
    /// Write a config from another tool's robot model.
    #[command(subcommand)]
    Import(ImportCommand),
    /// Inverse dynamics along a path: tensions, commanded lengths and cable speeds per sample.
    Trajectory(TrajectoryArgs),
}

/// `import`: the model formats read.
#[derive(Debug, Subcommand)]
pub enum ImportCommand {
    /// A CASPR model: its bodies and cables XML files.
    Caspr(ImportCasprArgs),
}

/// `import caspr`.
#[derive(Debug, Args)]
pub struct ImportCasprArgs {
    /// CASPR's bodies file (<bodies_system>: the link's mass, centre of mass, inertia).
    pub bodies: PathBuf,
    /// CASPR's cables file (<cables>: the cable sets).
    pub cables: PathBuf,
    /// The cable set to import [default: the file's default_cable_set].
    #[arg(long, value_name = "NAME")]
    pub cable_set: Option<String>,
    /// The config written (`-` for standard output).
    #[arg(short, long, value_name = "ROBOT.toml", default_value = "-")]
    pub output: PathBuf,
}

/// `trajectory`.
#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The path: time,x,y,z[,roll,pitch,yaw][,vx,vy,vz][,ax,ay,az][,wx,wy,wz][,alphax,alphay,alphaz].
    pub path: PathBuf,
    /// Output CSV (`-` for standard output).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the run's summary as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,
    /// Also draw the tensions (with the limits) and the cable speeds over time, the
    /// stretches that are not feasible shaded (.png or .svg).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Tension distribution.
    #[arg(long, value_parser = distribution_parser(), default_value = "min_norm")]
    pub distribution: cdpr_wfw::distribution::Distribution,
    /// Reference tension of the weighted distribution (N; default the mid-range).
    #[arg(long, value_name = "N")]
    pub reference_tension: Option<f64>,
    /// Extra columns: `margin` adds the capacity margin of each sample's wrench.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub columns: Vec<TrajectoryColumns>,
    /// Also check between the samples: halve each segment (at least twice) until
    /// neighbouring tensions differ by less than TOL N (or --between-depth halvings);
    /// a segment is infeasible if any sub-sample is.
    #[arg(long, value_name = "TOL")]
    pub between: Option<f64>,
    /// Most halvings of a segment under --between (1 to 20).
    #[arg(long, value_name = "D", default_value_t = cdpr_wfw::trajectory::DEFAULT_BETWEEN_DEPTH)]
    pub between_depth: u32,
    /// No summary on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Extra column groups of `trajectory`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrajectoryColumns {
    /// Capacity margin.
    Margin,
}

/// The distribution names come from the library's list.
fn distribution_parser(
) -> impl clap::builder::TypedValueParser<Value = cdpr_wfw::distribution::Distribution> {
    use cdpr_wfw::distribution::Distribution;
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Distribution::ALL.map(Distribution::name))
        .try_map(|s| Distribution::from_name(&s).ok_or("unknown distribution"))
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
    /// The voxel map (CSV written by analyze), or a box map (analyze --certify).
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

/// The effect families `--only`, `--exclude`, `--fix`, `--bound`, `--prior` and
/// `--calibration` take (a unit test keeps the list equal to the library's).
const FIT_EFFECTS_HELP: &str = "Effect families (for --only, --exclude, --fix, --bound, --prior, --calibration):\n  pulley_radius, elasticity, pulley_position, length_offset, cable_sag, length_scale, frame_offset, drift, time_lag, anchor_position, body_offset, length_poly, cable_lag, direction_offset\n(docs/fit.md says what each one is)";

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
    /// Print every alternative form, undetermined combination and removal reason
    /// (default: one page, the rest in --report).
    #[arg(long)]
    pub verbose: bool,
    /// Held-out samples: every:K, last:F (fraction, in time) or blocks:K (blocked
    /// cross-validation) [default: last:0.2, or the config's `[fit] holdout`].
    #[arg(long, value_name = "SPEC")]
    pub holdout: Option<cdpr_wfw::fit::settings::Holdout>,
    /// Bounds of an effect family in reported units (elasticity: EA in N), repeatable.
    #[arg(long = "bound", value_name = "FAMILY=MIN:MAX", value_parser = parse_bound)]
    pub bounds: Vec<(String, (f64, f64))>,
    /// A 1-sigma prior on an effect family around the declared values, repeatable.
    #[arg(long = "prior", value_name = "FAMILY=SIGMA", value_parser = parse_prior)]
    pub priors: Vec<(String, f64)>,
    /// How well a family's quantity was measured (1 sigma, reported units), repeatable:
    /// its range is +-3 sigma and its prior this sigma (`[fit.calibration]`).
    #[arg(long = "calibration", value_name = "FAMILY=SIGMA", value_parser = parse_prior)]
    pub calibration: Vec<(String, f64)>,
    /// Length measurement noise, 1 sigma (m): the final residual is tested against it.
    #[arg(long, value_name = "SIGMA")]
    pub noise_length: Option<f64>,
    /// Tension measurement noise, 1 sigma (N).
    #[arg(long, value_name = "SIGMA")]
    pub noise_tension: Option<f64>,
    /// Try only these effects (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "EFFECTS")]
    pub only: Option<Vec<String>>,
    /// Do not try these effects (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "EFFECTS")]
    pub exclude: Vec<String>,
    /// Keep these effects at the declared values (measured; comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "EFFECTS")]
    pub fix: Vec<String>,
    /// The encoders are relative: fit a zero per cable (default: when a reading is <= 0).
    #[arg(long)]
    pub relative_encoders: bool,
}

fn parse_bound(s: &str) -> Result<(String, (f64, f64)), String> {
    let err = || format!("\"{s}\": expected FAMILY=MIN:MAX, e.g. pulley_radius=0:0.1");
    let (f, r) = s.split_once('=').ok_or_else(err)?;
    let (lo, hi) = r.split_once(':').ok_or_else(err)?;
    let lo: f64 = lo.trim().parse().map_err(|_| err())?;
    let hi: f64 = hi.trim().parse().map_err(|_| err())?;
    Ok((f.trim().to_string(), (lo, hi)))
}

fn parse_prior(s: &str) -> Result<(String, f64), String> {
    let err = || format!("\"{s}\": expected FAMILY=SIGMA, e.g. pulley_position=0.005");
    let (f, v) = s.split_once('=').ok_or_else(err)?;
    Ok((f.trim().to_string(), v.trim().parse().map_err(|_| err())?))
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
    /// The reference voxel map (CSV), or a box map to check the grid NEW against.
    pub reference: PathBuf,
    /// The new voxel map (CSV).
    pub new: PathBuf,
    /// Absolute tension tolerance (N).
    #[arg(long, default_value = "1e-6")]
    pub tension_tol: f64,
    /// Relative tension tolerance.
    #[arg(long, default_value = "1e-9")]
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
    /// Treat a [[cable.dma]] table that disagrees with itself as an error.
    #[arg(long)]
    pub strict: bool,
    /// Tension-distribution method (same as --set solver.method=...).
    #[arg(long, value_parser = solver_parser())]
    pub solver: Option<SolverMethod>,
}

/// `analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Replace the load cases with this one acceleration (m/s^2).
    #[arg(long, value_name = "AX,AY,AZ", value_parser = parse_triple, allow_hyphen_values = true)]
    pub accel: Option<[f64; 3]>,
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
    /// eigenvalue k_min with its direction (elastic tension models only);
    /// `interference` adds min_cable_distance, the smallest distance between two
    /// cables' free segments (m); `margin` adds the capacity margin of the wrench set
    /// and the worst case's tension factor.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub columns: Vec<ColumnGroup>,
    /// Include the geometric term in the platform stiffness.
    #[arg(long)]
    pub geometric_stiffness: bool,
    /// Add a column `largest_tilt`: at each feasible position, the largest angle (rad,
    /// to 1e-4, up to pi/2) by which the platform can turn from its orientation about
    /// x (roll), y (pitch), z (yaw), or any horizontal axis (cone), either way, and stay
    /// feasible at every angle in between (scanned every degree, then bisected).
    #[arg(long, value_name = "AXIS", value_enum)]
    pub largest_tilt: Option<TiltArg>,
    /// Refine the feasibility boundary: subdivide only cells whose corners disagree,
    /// LEVELS times (down to step / 2^LEVELS), and write every point evaluated.
    #[arg(long, value_name = "LEVELS")]
    pub refine: Option<u32>,
    /// Certify boxes instead of sampling points: bisect the grid's extent (largest side
    /// first) up to DEPTH levels and label each box `in` (every position feasible),
    /// `out` (none is) or `undecided`, by interval analysis (docs/certify.md). The CSV
    /// has xmin,xmax,ymin,ymax,zmin,zmax,status,depth,cause,excess.
    #[arg(long, value_name = "DEPTH")]
    pub certify: Option<u32>,
    /// Compute only part K of N of the grid (1 <= K <= N) and write OUT.meta.json for `merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Also draw the standard pictures into this directory: front and back along X and
    /// Y, quarter sections, and the paper's slices at z = 0.2 and 0.4 m (a slice whose
    /// plane is not in the grid is skipped with a warning; `plot --slice z=H` draws any
    /// other).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Carry the calibration's uncertainty to every point: the covariance of a
    /// `fit --report` JSON (docs/uncertainty.md). Adds `p_feasible` and `robust`
    /// (sampled) or `margin_sigma`, `worst_margin` and `robust` (linear).
    #[arg(long, value_name = "REPORT.json")]
    pub uncertainty: Option<PathBuf>,
    /// Parameter draws of the sampled method (default 64), the same at every point.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Seed of the draws (default 0).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// A point is robustly feasible when p_feasible >= P (sampled method).
    #[arg(long, value_name = "P")]
    pub confidence: Option<f64>,
    /// How the uncertainty is carried: `sampled` (draws) or `linear` (the capacity
    /// margin's first-order worst case within --k sigma).
    #[arg(long, value_enum, value_name = "METHOD")]
    pub uncertainty_method: Option<UncertaintyMethodArg>,
    /// Sigmas of the linear worst case (default 3).
    #[arg(long, value_name = "K")]
    pub k: Option<f64>,
}

/// The methods of `--uncertainty-method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UncertaintyMethodArg {
    /// Parameter draws: p_feasible.
    Sampled,
    /// The margin's first-order worst case within k sigma.
    Linear,
}

/// Optional CSV column groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ColumnGroup {
    /// Cable-model columns.
    Cable,
    /// The smallest distance between cables, min_cable_distance (m).
    Interference,
    /// Capacity margin and tension factor.
    Margin,
}

/// The axis of `--largest-tilt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TiltArg {
    /// About x.
    Roll,
    /// About y.
    Pitch,
    /// About z.
    Yaw,
    /// About any horizontal axis.
    Cone,
}

impl From<TiltArg> for cdpr_wfw::workspace::TiltAxis {
    fn from(a: TiltArg) -> Self {
        match a {
            TiltArg::Roll => Self::Roll,
            TiltArg::Pitch => Self::Pitch,
            TiltArg::Yaw => Self::Yaw,
            TiltArg::Cone => Self::Cone,
        }
    }
}

/// `pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Replace the load cases with this one acceleration (m/s^2).
    #[arg(long, value_name = "AX,AY,AZ", value_parser = parse_triple, allow_hyphen_values = true)]
    pub accel: Option<[f64; 3]>,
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
    /// Tension distribution of every feasible load case (the verdict does not depend on it).
    #[arg(long, value_parser = distribution_parser(), default_value = "min_norm")]
    pub distribution: cdpr_wfw::distribution::Distribution,
    /// Reference tension of the weighted distribution (N; default the mid-range).
    #[arg(long, value_name = "N")]
    pub reference_tension: Option<f64>,
}

/// The solver names come from the library's list, so the help and the check agree.
fn solver_parser() -> impl clap::builder::TypedValueParser<Value = SolverMethod> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(SolverMethod::ALL.map(SolverMethod::name))
        .try_map(|s| SolverMethod::from_name(&s).ok_or("unknown solver method"))
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

/// Parses `X,Y,Z` (three finite numbers) for `--at` and `--accel`.
pub fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three comma-separated numbers X,Y,Z, got \"{s}\""
        ));
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && x.abs() <= cdpr_wfw::config::MAX_MAGNITUDE)
            .ok_or_else(|| {
                format!(
                    "\"{p}\" is not a finite number of magnitude at most {:e} (in \"{s}\")",
                    cdpr_wfw::config::MAX_MAGNITUDE
                )
            })?;
    }
    Ok(v)
}

/// Parses `--slice z=0.4` (also `x=...`, `y=...`).
pub fn parse_slice(s: &str) -> Result<Slice, String> {
    let bad = |why: &str| {
        format!(
            "--slice \"{s}\": {why}: expected AXIS=VALUE with AXIS x, y or z and VALUE in metres, e.g. z=0.4"
        )
    };
    let (axis, value) = s.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let axis = match axis.trim() {
        "x" | "X" => 0,
        "y" | "Y" => 1,
        "z" | "Z" => 2,
        _ => return Err(bad("unknown axis")),
    };
    let value: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| bad("the value is not a finite number"))?;
    Ok(Slice { axis, value })
}

/// `iso, front-x, ... or back-y`: a list of names in prose.
fn one_of(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Parses a `--view` name (the names are the library's).
pub fn parse_view(s: &str) -> Result<View, String> {
    View::ALL
        .into_iter()
        .find(|v| v.name() == s.trim())
        .ok_or_else(|| {
            format!(
                "--view: unknown view \"{s}\": expected {}",
                one_of(&View::ALL.map(View::name))
            )
        })
}

/// Parses a `--section` name; `none` is another name of `full`.
pub fn parse_section(s: &str) -> Result<Section, String> {
    match s.trim() {
        "none" => Ok(Section::Full),
        t => Section::ALL
            .into_iter()
            .find(|x| x.name() == t)
            .ok_or_else(|| format!("--section: unknown section \"{s}\": expected quarter")),
    }
}

/// `--color`: `feasible` or a column name.
pub fn parse_coloring(s: &str) -> Coloring {
    match s.trim() {
        "feasible" => Coloring::Feasible,
        other => Coloring::Column(other.to_string()),
    }
}

/// Parses `--size WIDTHxHEIGHT` in pixels.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!(
            "--size \"{s}\": expected WIDTHxHEIGHT in pixels, each {} to {}, e.g. 1000x800",
            SIZE_LIMITS.0, SIZE_LIMITS.1
        )
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    let ok = |v: u32| (SIZE_LIMITS.0..=SIZE_LIMITS.1).contains(&v);
    if ok(w) && ok(h) {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

/// Parses `--range MIN,MAX` for the colour scale.
pub fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("--range \"{s}\": expected MIN,MAX, two finite numbers with MIN < MAX");
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if a.is_finite() && b.is_finite() && a < b {
        Ok((a, b))
    } else {
        Err(bad())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    /// The help prints the defaults as written ("1e-6", not "0.000001"); they must be the
    /// library's constants.
    #[test]
    fn compare_defaults_are_the_library_constants() {
        let cli = Cli::try_parse_from(["cdpr-wfw", "compare", "a.csv", "b.csv"]).unwrap();
        let Command::Compare(c) = cli.command else {
            panic!("not compare")
        };
        assert_eq!(c.tension_tol, cdpr_wfw::compare::DEFAULT_TENSION_TOL);
        assert_eq!(c.rel_tol, cdpr_wfw::compare::DEFAULT_REL_TOL);
        assert_eq!(c.max_flips, cdpr_wfw::compare::DEFAULT_MAX_FLIPS);
    }

    /// `fit --help` names every effect family the library has, and only those.
    #[test]
    fn fit_help_lists_the_effect_families() {
        let mut names: Vec<&str> = cdpr_wfw::fit::robot::Effect::ALL
            .iter()
            .map(|e| e.name())
            .collect();
        names.dedup();
        let listed = FIT_EFFECTS_HELP.lines().nth(1).unwrap().trim();
        assert_eq!(listed, names.join(", "));
    }

    /// `sweep --help` listed `--accel`, which sweep cannot use.
    #[test]
    fn sweep_offers_no_accel() {
        let mut cmd = Cli::command();
        let sweep = cmd.find_subcommand_mut("sweep").unwrap();
        assert!(sweep.get_arguments().all(|a| a.get_id() != "accel"));
        let analyze = cmd.find_subcommand_mut("analyze").unwrap();
        assert!(analyze.get_arguments().any(|a| a.get_id() == "accel"));
    }

    #[test]
    fn values_parse_or_say_what_is_expected() {
        assert_eq!(
            parse_slice("z=0.4").unwrap(),
            Slice {
                axis: 2,
                value: 0.4
            }
        );
        assert_eq!(parse_slice(" X = -0.1 ").unwrap().axis, 0);
        for bad in ["z", "q=1", "z=", "z=inf", "z=1=2"] {
            let e = parse_slice(bad).unwrap_err();
            assert!(e.contains("expected AXIS=VALUE"), "{e}");
        }
        for v in View::ALL {
            assert_eq!(parse_view(v.name()).unwrap(), v);
        }
        let e = parse_view("top").unwrap_err();
        assert!(
            e.ends_with("expected iso, front-x, back-x, front-y or back-y"),
            "{e}"
        );
        assert_eq!(parse_section("quarter").unwrap(), Section::Quarter);
        assert_eq!(parse_section("none").unwrap(), Section::Full);
        assert!(parse_section("half").is_err());
        assert_eq!(parse_coloring("feasible"), Coloring::Feasible);
        assert_eq!(parse_coloring("t2"), Coloring::Column("t2".into()));
        assert_eq!(parse_size("640x480").unwrap(), (640, 480));
        for bad in ["640", "0x480", "640x99999", "axb"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_range("0,4000").unwrap(), (0.0, 4000.0));
        for bad in ["4000,0", "1,1", "a,1", "1"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_triple("1, -2,3e-1").unwrap(), [1.0, -2.0, 0.3]);
        for bad in ["1,2", "1,2,nan", "1,2,1e300", "a,b,c"] {
            assert!(parse_triple(bad).is_err(), "{bad}");
        }
        assert_eq!(
            "2/8".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 8 }
        );
    }
}
