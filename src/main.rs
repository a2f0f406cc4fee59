//! `ftql` command line: parse, dispatch one function per subcommand, map errors to exit codes
//! (0 success, 1 failure, 2 bad input — flags, files, ranges).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    // First of all: a build for another CPU stops here with a message, not with SIGILL later
    // (src/cpu.rs: general registers and write(2) only, until the check has passed).
    let missing = ftql::cpu::missing_mask();
    if missing != 0 {
        #[cfg(unix)]
        ftql::cpu::report(missing);
        return ExitCode::from(2);
    }
    // A closed pipe (`ftql ... | head`) ends the program quietly with SIGPIPE's status, as other
    // command-line tools do. Rust's runtime ignores SIGPIPE, so `print!` would panic instead.
    #[cfg(unix)]
    // SAFETY: restores the default disposition of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args = cli::Cli::parse();
    match cli::dispatch(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The error and its causes, each once: the library's messages already name their
            // source, so a cause whose text the message holds is not repeated.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            eprintln!("error: {msg}");
            ExitCode::from(cli::exit_code(&e))
        }
    }
}
