//! The `scara` command: parses arguments and hands each subcommand to the library. No control
//! logic lives here.

// Small functions (CONTRIBUTING): none over `too-many-lines-threshold` (clippy.toml, 80).
#![warn(clippy::too_many_lines)]

mod args;
mod bench;
mod check;
mod ctl;
mod design;
mod emulator;
mod fuzzy_surface;
mod identify;
mod launch;
mod monitor;
mod plant;
mod process;
mod report;
mod reset;
mod simulate;
mod tune;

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
    /// Bring up the process set (planner, controller, plant) and run the path.
    Launch(launch::LaunchArgs),
    /// Watch a running set live: terminal UI, or headless lines; record it to MCAP.
    Monitor(monitor::MonitorArgs),
    /// A servo-controller board in software (the plant model behind the device protocol).
    DeviceEmulator(emulator::EmulatorArgs),
    /// Clear a latched plant or bridge fault (the operator's explicit reset).
    Reset(reset::ResetArgs),
    /// An operator's request to the running set: `estop`, `reset`.
    Ctl(ctl::CtlArgs),
    /// Run the path offline (planner, controller and simulated arm in one process).
    Simulate(simulate::SimulateArgs),
    /// Run several configurations offline and show their metrics side by side.
    Compare(simulate::CompareArgs),
    /// Plot one or several runs: directories written by `simulate --out` or `launch --out`, or MCAP recordings.
    Report(report::ReportArgs),
    /// Validate a configuration and evaluate the sliding-mode existence conditions (Eqs. 6-9).
    Check(check::CheckArgs),
    /// Commissioning: excite each axis, fit J, B (and Coulomb friction) per axis, write
    /// `[controller.identified]`.
    Identify(identify::IdentifyArgs),
    /// Commissioning: the sliding gains from `[controller.identified]` with a stated margin to
    /// Eqs. 6-9, written as a configuration layer.
    Design(design::DesignArgs),
    /// Commissioning: tune the fuzzy-SMC's scaling factors and dead zones over several scenarios
    /// with an evolutionary optimiser.
    Tune(tune::TuneArgs),
    /// The fuzzy output surface (before K3) on a grid over [-1, 1]², as CSV.
    FuzzySurface(fuzzy_surface::FuzzySurfaceArgs),
    /// The plant process (the simulated arm, clock master of the set); or, with a subcommand,
    /// the simulated plant on its own.
    #[command(args_conflicts_with_subcommands = true)]
    Plant {
        #[command(subcommand)]
        command: Option<plant::PlantCommand>,
        #[command(flatten)]
        process: process::ProcessArgs,
    },
    /// The controller process: the control law between joint states and commands.
    Controller(process::ControllerArgs),
    /// The trajectory-planner process: streams the references ahead of the plant.
    Planner(process::PlannerArgs),
    /// Benchmarks of the project that print their figures.
    Bench {
        #[command(subcommand)]
        command: bench::BenchCommand,
    },
}

#[global_allocator]
static ALLOCATOR: bus::alloc_counter::CountingAllocator = bus::alloc_counter::CountingAllocator;

fn main() -> ExitCode {
    bus::stop::default_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Launch(a) => launch::launch(&a),
        Command::Monitor(a) => monitor::monitor(&a),
        Command::Reset(a) => reset::reset(&a),
        Command::Ctl(a) => ctl::ctl(&a),
        Command::DeviceEmulator(a) => emulator::device_emulator(&a),
        Command::Simulate(a) => simulate::simulate(&a),
        Command::Compare(a) => simulate::compare(&a),
        Command::Report(a) => report::report(&a),
        Command::Check(a) => check::check(&a),
        Command::Identify(a) => identify::identify(&a),
        Command::Design(a) => design::design(&a),
        Command::Tune(a) => tune::tune(&a),
        Command::FuzzySurface(a) => fuzzy_surface::fuzzy_surface(&a),
        Command::Plant {
            command: Some(command),
            ..
        } => plant::run(&command),
        Command::Plant {
            command: None,
            process: p,
        } => process::plant(&p),
        Command::Controller(a) => process::controller(&a),
        Command::Planner(a) => process::planner(&a),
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
