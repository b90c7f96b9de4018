//! The `scara` command: parses arguments and hands each subcommand to the library. No control
//! logic lives here.

mod bench;
mod check;
mod fuzzy_surface;
mod plant;
mod report;
mod simulate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// SCARA fuzzy-sliding-mode control stack.
#[derive(Parser)]
#[command(name = "scara", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the path offline (planner, controller and simulated arm in one process).
    Simulate(simulate::SimulateArgs),
    /// Run several configurations offline and show their metrics side by side.
    Compare(simulate::CompareArgs),
    /// Plot one or several runs (directories written by `simulate --out`).
    Report(report::ReportArgs),
    /// Validate a configuration and evaluate the sliding-mode existence conditions (Eqs. 6-9).
    Check(check::CheckArgs),
    /// The fuzzy output surface (before K3) on a grid over [-1, 1]², as CSV.
    FuzzySurface(fuzzy_surface::FuzzySurfaceArgs),
    /// The simulated plant on its own.
    Plant {
        #[command(subcommand)]
        command: plant::PlantCommand,
    },
    /// Benchmarks of the project that print their figures.
    Bench {
        #[command(subcommand)]
        command: bench::BenchCommand,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(a) => simulate::simulate(&a),
        Command::Compare(a) => simulate::compare(&a),
        Command::Report(a) => report::report(&a),
        Command::Check(a) => check::check(&a),
        Command::FuzzySurface(a) => fuzzy_surface::fuzzy_surface(&a),
        Command::Plant { command } => plant::run(&command),
        Command::Bench { command } => bench::run(&command),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
