//! `ftql` command line: parse, dispatch one function per subcommand, map errors to exit codes
//! (0 success, 1 failure, 2 bad input — flags, files, ranges).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::dispatch(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(cli::exit_code(&e))
        }
    }
}
