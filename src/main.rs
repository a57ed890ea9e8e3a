//! The `cdpr-wfw` binary: parse arguments, call the library, report, set the exit code
//! (0 success, 1 internal failure, 2 bad input).

mod cli;

use cdpr_wfw::commands::{self, AnalyzeOptions, ConfigSource, PoseOptions};
use cdpr_wfw::Result;
use clap::Parser;
use cli::{Cli, Command, ConfigArgs};
use std::process::ExitCode;

fn source(c: ConfigArgs) -> ConfigSource {
    ConfigSource {
        path: c.config,
        sets: c.sets,
        accel: c.accel,
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Analyze(a) => {
            let opts = AnalyzeOptions {
                source: source(a.config),
                output: a.output,
                summary: a.summary,
                threads: a.threads,
            };
            let (summary, warnings) = commands::analyze(&opts)?;
            for w in warnings {
                eprintln!("warning: {w}");
            }
            if !a.quiet {
                eprintln!("{}", summary.line());
            }
        }
        Command::Pose(p) => {
            let opts = PoseOptions {
                source: source(p.config),
                at: p.at,
            };
            let report = commands::pose(&opts)?;
            if p.json {
                let text = serde_json::to_string_pretty(&report)
                    .map_err(|e| cdpr_wfw::Error::Internal(e.to_string()))?;
                println!("{text}");
            } else {
                print!("{}", report.to_text());
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
