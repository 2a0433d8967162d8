//! The command line: argument parsing (clap) in two stages, raw flags then the objects the work
//! needs, one file per subcommand. [`error`] is the one place where errors become messages and
//! exit codes.
//!
//! Exit codes (all commands): 0 success / certified; 1 a valid answer that is "no" (not
//! certified, requirement not met, verify rejected the certificate); 2 bad input or usage;
//! 3 numerically inconclusive.

/// `println!` to stdout that ignores write errors: a closed pipe (`delaycert ... | head`) ends
/// the output quietly instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `print!` to stdout that ignores write errors (see `outln!`).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

pub mod certify;
pub mod error;
pub mod inspect;
pub mod margin;
pub mod simulate;
pub mod verify;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub use error::CliError;

const EXIT_CODES: &str =
    "Exit codes: 0 success/certified, 1 a valid \"no\" (not certified, requirement not met, \
certificate rejected), 2 bad input or usage, 3 numerically inconclusive.";

/// delaycert: how much communication delay a multi-ship formation controller survives, with proof.
#[derive(Parser, Debug)]
#[command(name = "delaycert", version, about, after_help = EXIT_CODES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Show what was read from a topology file: graph, spanning tree, E and F, delay-free stability.
    Inspect(inspect::InspectArgs),
    /// Find the largest delay eq. 66 certifies, cross-check it, write the report (CI gate).
    Certify(certify::CertifyArgs),
    /// Exact delay margin, crossings and stability intervals of the closed loop.
    Margin(margin::MarginArgs),
    /// Simulate the closed-loop formation under delay.
    Simulate(simulate::SimulateArgs),
    /// Re-check a report's certificate in exact arithmetic, without the SDP solver.
    Verify(verify::VerifyArgs),
}

/// Output format shared by the subcommands.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// For a person.
    #[default]
    Text,
    /// Only JSON on stdout; diagnostics on stderr.
    Json,
    /// JUnit XML (certify only).
    Junit,
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match &cli.command {
        Command::Inspect(a) => inspect::run(a),
        Command::Certify(a) => certify::run(a),
        Command::Margin(a) => margin::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Verify(a) => verify::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => error::report(&e),
    }
}
