//! The `wmr` command-line program.

use clap::{Parser, Subcommand};

mod cli;

/// Kinematics and dynamics of redundantly actuated wheeled mobile robots.
#[derive(Parser)]
#[command(name = "wmr", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a model on JSON lines from standard input (docs/model.md §9).
    Eval(cli::eval::Args),
    /// Inverse kinematics and dynamics, load distribution and forward dynamics of a manoeuvre.
    Simulate(cli::simulate::Args),
    /// Slip-robust odometry on JSON lines from standard input (docs/model.md §11).
    Odometry(cli::odometry::Args),
    /// Derive and emit a vehicle's model: op counts, timings, generated Rust.
    Derive(cli::derive::Args),
    /// Draw a vehicle's geometry from above (SVG or PNG).
    Draw(cli::draw::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(a) => cli::eval::run(a),
        Command::Simulate(a) => cli::simulate::run(a),
        Command::Odometry(a) => cli::odometry::run(a),
        Command::Derive(a) => cli::derive::run(a),
        Command::Draw(a) => cli::draw::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
