//! The `obstacle_forecaster` binary: parses arguments, calls one command, maps errors to exit codes.

use clap::{Parser, Subcommand};
use obstacle_forecaster::cli;

/// mimalloc: per-thread heaps that return freed pages. With glibc's allocator the node's resident
/// size kept growing under load (the forecast, identification and DDS threads' arenas
/// fragmenting; docs/node_benchmark.md).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "obstacle_forecaster",
    version,
    about = "Forecasts moving obstacles with weak-form SINDy"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Score forecasting methods on a trajectory file (CSV / Gazebo .txt / `projectile`).
    Eval(cli::eval::Args),
    /// Simulate a scenario and write a rosbag2 MCAP bag.
    Simulate(cli::simulate::Args),
    /// Convert between CSV and rosbag2 MCAP.
    Convert(cli::convert::Args),
    /// Run the ROS 2 node.
    Run(cli::run::Args),
    /// Replay a bag through the node's pipeline.
    Replay(cli::replay::Args),
    /// Simulate, forecast and score a UAV flight end to end (no ROS install needed).
    Demo(cli::demo::Args),
    /// Print the messages of obstacle_forecaster_msgs with their DDS type names and type hashes.
    Interfaces(cli::interfaces::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(a) => cli::eval::main(a),
        Command::Simulate(a) => cli::simulate::main(a),
        Command::Convert(a) => cli::convert::main(a),
        Command::Run(a) => cli::run::main(a),
        Command::Replay(a) => cli::replay::main(a),
        Command::Demo(a) => cli::demo::main(a),
        Command::Interfaces(a) => cli::interfaces::main(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // The cause chain, without repeating a cause a message already quotes.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg.push_str(": ");
                    msg.push_str(&c);
                }
            }
            eprintln!("error: {msg}");
            std::process::ExitCode::from(1)
        }
    }
}
