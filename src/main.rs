//! The `wmr` program.
//!
//! Exit status: 0 success; 1 an error (one line on standard error: bad input, a refused
//! or unwritable output, a closed or full standard output); 2 a command line clap refuses;
//! 130 and 143 SIGINT and SIGTERM (temporaries removed first).

// Standard output goes through `cli::print`, whose errors are returned: a `print!` would
// panic on a closed pipe or a full disk.
#![deny(clippy::print_stdout)]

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
    /// The fastest timing of a manoeuvre's path that no wheel slips on (docs/model.md §20).
    Plan(cli::plan::Args),
    /// Slip-robust odometry on JSON lines from standard input (docs/model.md §11).
    Odometry(cli::odometry::Args),
    /// Derive and emit a vehicle's model: op counts, timings, generated Rust.
    Derive(cli::derive::Args),
    /// Draw a vehicle's geometry from above (SVG or PNG).
    Draw(cli::draw::Args),
    /// Write a vehicle as a model other engines load: MuJoCo's MJCF or URDF (docs/model.md §22).
    Export(cli::export::Args),
}

/// The last line of defence: a panic of `print!` on a failed standard output or error
/// (none should remain) ends the program with one line and exit 1, temporaries removed.
fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        match cli::print::print_panic_message(payload) {
            Some(line) => {
                if let Some(line) = line {
                    cli::print::err_line(line);
                }
                wmr_files::cleanup::clean_up_and_exit(1);
            }
            None => default(info),
        }
    }));
}

fn main() {
    install_panic_hook();
    cli::signals::install();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to standard output, usage errors to standard error.
            if let Err(io) = e.print() {
                if !e.use_stderr() {
                    cli::print::err_line(format!("error: {}", cli::print::stdout_error(io)));
                }
                std::process::exit(1);
            }
            std::process::exit(e.exit_code());
        }
    };
    let result = match cli.command {
        Command::Eval(a) => cli::eval::run(a),
        Command::Simulate(a) => cli::simulate::run(a),
        Command::Plan(a) => cli::plan::run(a),
        Command::Odometry(a) => cli::odometry::run(a),
        Command::Derive(a) => cli::derive::run(a),
        Command::Draw(a) => cli::draw::run(a),
        Command::Export(a) => cli::export::run(a),
    };
    if let Err(e) = result {
        cli::print::err_line(format!("error: {e}"));
        std::process::exit(1);
    }
}
