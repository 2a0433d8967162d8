//! The command line: argument parsing (clap) in two stages, raw flags then the library's typed
//! requests ([`delaycert::pipeline`]), one file per subcommand that renders the typed run as
//! text, JSON or JUnit. [`error`] is the one place where errors become messages and exit codes.
//!
//! Exit codes (all commands): 0 success / certified; 1 a valid answer that is "no" (not
//! certified, requirement not met, verify rejected the certificate); 2 bad input or usage;
//! 3 numerically inconclusive.

/// `println!` to stdout that ignores write errors (kept for the subcommands not yet moved to
/// [`emit`]).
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

pub mod args;
pub mod certify;
pub mod error;
pub mod inspect;
pub mod margin;
pub mod merge;
pub mod output;
pub mod plots;
pub mod simulate;
pub mod sweep;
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
    /// Find the largest delay a criterion certifies (eq. 66 by default), cross-check it, write the report (CI gate).
    Certify(certify::CertifyArgs),
    /// Exact delay margin, crossings and stability intervals of the closed loop.
    Margin(margin::MarginArgs),
    /// Simulate the closed-loop formation under delay.
    Simulate(simulate::SimulateArgs),
    /// Re-check a report's certificate in exact arithmetic, without the SDP solver.
    Verify(verify::VerifyArgs),
    /// Design map: certified delay, exact margin and ratio over a grid of gains (sharded runs too).
    Sweep(sweep::SweepArgs),
    /// Join the parts of a sharded sweep into the unsharded gain map (checks they belong together).
    Merge(merge::MergeArgs),
}

/// Writes `text` to stdout. A closed pipe (`delaycert ... | head`) ends the output quietly;
/// any other write error (a full disk behind a redirection) is an error naming stdout.
pub fn emit(text: &str) -> Result<(), CliError> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(source) => Err(CliError::Io {
            path: "standard output".into(),
            source,
        }),
    }
}

/// A flag set by the first Ctrl-C (SIGINT): long jobs stop and report what they have proven.
/// A second Ctrl-C ends the process at once (exit 130). `None` when no handler could be set.
pub fn interrupt_flag() -> Option<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let flag = Arc::new(AtomicBool::new(false));
    let seen = flag.clone();
    ctrlc::set_handler(move || {
        if seen.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        note("interrupted: finishing the current solve, then reporting what is proven (Ctrl-C again to abort)");
    })
    .ok()?;
    Some(flag)
}

/// A line on stderr that never panics (stderr may be closed: `2>&1 | head -c 1`).
pub fn note(line: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            if code == 2 {
                if let Some(format) = structured_error_format() {
                    let first = e.to_string();
                    let first = first.lines().next().unwrap_or("usage error");
                    let _ = emit(&certify::error_output(
                        format,
                        first.trim_start_matches("error: "),
                    ));
                }
            }
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match &cli.command {
        Command::Inspect(a) => inspect::run(a),
        Command::Certify(a) => match certify::run(a) {
            Err(e) => {
                if let Some(format) = a.structured_format() {
                    let _ = emit(&certify::error_output(format, &e.to_string()));
                }
                Err(e)
            }
            ok => ok,
        },
        Command::Margin(a) => margin::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Sweep(a) => structured(sweep::run(a), a.structured_format()),
        Command::Merge(a) => structured(merge::run(a), a.structured_format()),
    };
    match result {
        Ok(code) => code,
        Err(e) => error::report(&e),
    }
}

/// `sweep`/`merge` with `--format junit|json`: an error still leaves a well-formed document on
/// stdout (as `certify`'s).
fn structured(
    result: Result<ExitCode, CliError>,
    format: Option<sweep::SweepFormat>,
) -> Result<ExitCode, CliError> {
    if let (Err(e), Some(f)) = (&result, format) {
        let f = match f {
            sweep::SweepFormat::Junit => certify::CertifyFormat::Junit,
            _ => certify::CertifyFormat::Json,
        };
        let _ = emit(&certify::error_output(f, &e.to_string()));
    }
    result
}

/// `certify` with `--format junit` or `json`: bad input still gives CI a well-formed file on
/// stdout (a JUnit `<error>` test case, or a JSON error object), besides the message on stderr.
pub fn structured_error_format() -> Option<certify::CertifyFormat> {
    let args: Vec<String> = std::env::args().collect();
    if !matches!(
        args.get(1).map(String::as_str),
        Some("certify" | "sweep" | "merge")
    ) {
        return None;
    }
    let mut it = args.iter().skip(2);
    while let Some(a) = it.next() {
        let value = if a == "--format" {
            it.next().map(String::as_str)
        } else {
            a.strip_prefix("--format=")
        };
        match value {
            Some("junit") => return Some(certify::CertifyFormat::Junit),
            Some("json") => return Some(certify::CertifyFormat::Json),
            _ => {}
        }
    }
    None
}
