//! `horizon`: real-time collision-free motion planning for planar arms.
//! A thin dispatcher: parsing here, the work in `horizon_cli::commands`.
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use horizon_cli::commands;

#[derive(Parser)]
#[command(
    name = "horizon",
    version,
    about = "Real-time collision-free motion planning for planar robot arms",
    long_about = "Real-time collision-free motion planning for planar robot arms.\n\n\
horizon plans optimal, collision-free motions for serial-link planar arms among \
moving obstacles (a receding-horizon optimal control problem) and executes them in \
real time. Problems are described in TOML files: arms in data/arms/, one-shot \
scenarios in data/scenarios/, receding-horizon experiments in data/experiments/.\n\n\
Examples:\n  \
horizon check data/scenarios/s1.toml\n  \
horizon check data/scenarios/*.toml data/experiments/*.toml --json\n  \
horizon solve data/scenarios/s1.toml --method hermite-simpson --nodes 24 --out out/s1\n  \
horizon compare data/scenarios/s1.toml data/scenarios/s4.toml --out out/compare\n  \
horizon run data/experiments/default.toml --out out/run\n  \
horizon goal --set lab 0.8 0.4                # to `horizon run --set lab`\n  \
horizon up --set lab            # until Ctrl-C; then `horizon status --set lab`\n  \
horizon soak --duration 10m      # random goals and obstacles; soak.csv, soak.json, plots\n  \
horizon doctor\n  \
horizon deploy systemd --out out/units\n  \
horizon messages --json       # the wire layouts, for other languages\n  \
horizon run --record run.mcap && horizon report run.mcap --out out/rec   # MCAP, for Foxglove\n\n\
Exit status: 0 success (a solve that ends almost_solved included: see `horizon solve \
--help`); 1 a well-formed problem is impossible or a task failed; 2 a file or the \
command line is invalid (every count, duration and rate has a bound, given in each \
command's --help, refused naming the flag or key and the bound); 3 the solver did not \
succeed. Reasons go to stderr."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Check(commands::check::Args),
    Solve(commands::solve::Args),
    Compare(commands::compare::Args),
    Run(commands::run::Args),
    Goal(commands::goal::Args),
    Doctor(commands::doctor::Args),
    Up(commands::up::Args),
    Status(commands::status::Args),
    Soak(commands::soak::Args),
    Deploy(commands::deploy::Args),
    Messages(commands::messages::Args),
    Record(commands::record::Args),
    Report(commands::report::Args),
    Replay(commands::replay::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let status = match cli.command {
        Command::Check(args) => commands::check::run(&args),
        Command::Solve(args) => commands::solve::run(&args),
        Command::Compare(args) => commands::compare::run(&args),
        Command::Run(args) => commands::run::run(&args),
        Command::Goal(args) => commands::goal::run(&args),
        Command::Doctor(args) => commands::doctor::run(&args),
        Command::Up(args) => commands::up::run(&args),
        Command::Status(args) => commands::status::run(&args),
        Command::Soak(args) => commands::soak::run(&args),
        Command::Deploy(args) => commands::deploy::run(&args),
        Command::Messages(args) => commands::messages::run(&args),
        Command::Record(args) => commands::record::run(&args),
        Command::Report(args) => commands::report::run(&args),
        Command::Replay(args) => commands::replay::run(&args),
    };
    ExitCode::from(status)
}
