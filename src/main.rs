//! The `cdpr-wfw` binary: parse arguments, call the library, report, set the exit code
//! (0 success, 1 internal failure, 2 bad input, 130 interrupted).

mod cli;

use cdpr_wfw::commands::{
    self, AnalyzeOptions, ConfigSource, ExportOptions, PlotOptions, PoseOptions,
};
use cdpr_wfw::compare;
use cdpr_wfw::export::write_json;
use cdpr_wfw::{Error, Result};
use clap::Parser;
use cli::{Cli, Command, ConfigArgs};
use std::path::Path;
use std::process::ExitCode;

fn source(c: ConfigArgs) -> ConfigSource {
    let mut sets = c.sets;
    if let Some(m) = c.solver {
        sets.push(format!("solver.method=\"{m}\""));
    }
    ConfigSource {
        path: c.config,
        sets,
        accel: c.accel,
        strict: c.strict,
    }
}

fn run(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Analyze(a) => {
            if a.plot.is_some() && a.output == Path::new("-") {
                return Err(Error::Usage(
                    "--plot needs the voxel map in a file: give -o FILE.csv".into(),
                ));
            }
            let opts = AnalyzeOptions {
                source: source(a.config),
                output: a.output,
                summary: a.summary,
                threads: a.threads,
                cable_columns: a.columns.contains(&cli::ColumnGroup::Cable),
                geometric_stiffness: a.geometric_stiffness,
                shard: a.shard,
                progress: !a.quiet,
                refine: a.refine,
            };
            let (summary, warnings) = commands::analyze(&opts)?;
            for w in warnings {
                eprintln!("warning: {w}");
            }
            if !a.quiet {
                eprintln!("{}", summary.line());
            }
            if let Some(dir) = &a.plot {
                let (written, warnings) =
                    commands::plot_standard_set(&opts.output, dir, Some(&opts.source))?;
                for w in warnings {
                    eprintln!("warning: {w}");
                }
                if !a.quiet {
                    eprintln!("wrote {} pictures to {}", written.len(), dir.display());
                }
            }
        }
        Command::Plot(p) => {
            let opts = PlotOptions {
                input: p.input,
                output: p.output,
                slice: p.slice,
                view: p.view,
                section: p.section,
                color: p.color,
                frame: p.frame.map(|path| ConfigSource {
                    path,
                    ..ConfigSource::default()
                }),
                size: p.size,
                range: p.range,
            };
            commands::plot(&opts)?;
        }
        Command::Export(e) => {
            let opts = ExportOptions {
                input: e.input,
                vtk: e.vtk,
            };
            commands::export(&opts)?;
        }
        Command::Pose(p) => {
            let opts = PoseOptions {
                source: source(p.config),
                at: p.at,
                geometric_stiffness: p.geometric_stiffness,
            };
            let report = commands::pose(&opts)?;
            if p.json {
                let text = serde_json::to_string_pretty(&report)
                    .map_err(|e| cdpr_wfw::Error::Internal(e.to_string()))?;
                println!("{text}");
            } else {
                print!("{}", report.to_text(p.compare_models));
            }
        }
        Command::Compare(c) => {
            let opts = compare::CompareOptions {
                tension_tol: c.tension_tol,
                rel_tol: c.rel_tol,
                max_flips: c.max_flips,
            };
            let report = match compare::compare_files(&c.reference, &c.new, &opts) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(e.exit_code() as u8);
                }
            };
            let mut stdout = std::io::stdout().lock();
            report
                .write_table(&mut stdout)
                .map_err(|e| Error::io("cannot write", Path::new("standard output"), e))?;
            if let Some(path) = &c.report {
                write_json(path, &report.to_json())?;
            }
            return Ok(report.exit_code() as u8);
        }
        Command::Merge(m) => {
            let rows = commands::merge(&commands::MergeOptions {
                parts: m.parts,
                output: m.output.clone(),
            })?;
            eprintln!("merged {rows} rows into {}", m.output.display());
        }
        Command::Sweep(s) => {
            let rows = commands::sweep(&commands::SweepOptions {
                source: source(s.config),
                direction: s.accel_along,
                magnitudes: s.magnitudes,
                output: s.output,
                threads: s.threads,
            })?;
            eprintln!("{rows} sweep rows");
        }
        Command::Fit(f) => {
            let out = commands::fit(&commands::FitOptions {
                config: f.config,
                measurements: f.measurements,
                output: f.output,
                report: f.report,
            })?;
            eprint!("{}", out.table);
        }
        Command::Dma(d) => {
            let out = commands::dma(&commands::DmaOptions {
                series: d.series,
                settings: cdpr_wfw::fit::dma::DmaSettings {
                    frequency: d.frequency,
                    sample_length: d.sample_length,
                    diameter: d.diameter,
                },
                report: d.report,
            })?;
            eprint!("{}", out.table);
        }
        Command::Simulate(s) => {
            let opts = cdpr_wfw::simulate::SimulateOptions {
                poses: s.poses,
                seed: s.seed,
                noise_length: s.noise_length,
                noise_tension: s.noise_tension,
                tensions: !s.no_tensions,
            };
            commands::simulate(&s.truth, &opts, &s.output)?;
        }
        Command::SimulateDma(s) => {
            commands::simulate_dma(
                &s.truth,
                s.seed,
                s.noise_force,
                s.noise_elongation,
                &s.output,
            )?;
        }
    }
    Ok(0)
}

/// Exit code of a run ended by SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells do).
const INTERRUPTED: i32 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // NB: a signal ends the process without running destructors: remove the temporary
    // files of unfinished outputs here, so an interrupted run leaves nothing behind.
    if let Err(e) = ctrlc::set_handler(|| {
        cdpr_wfw::export::remove_unfinished();
        eprintln!("interrupted: unfinished output files removed");
        std::process::exit(INTERRUPTED);
    }) {
        eprintln!("warning: cannot handle interruption ({e}); an interrupted run may leave a temporary file");
    }
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
