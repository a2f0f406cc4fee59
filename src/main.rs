//! `ftql` command line: parse, dispatch one function per subcommand, map errors to exit codes
//! (0 success, 1 failure, 2 bad input — flags, files, ranges).

mod cli;

use clap::FromArgMatches;
use std::process::ExitCode;

/// First of all, before Rust's runtime and `main`: a build for another CPU stops with a message
/// and exit code 2, not with SIGILL later. The check is baseline C (src/cpu.rs says why), and
/// `.init_array` runs it before any code the compiler vectorised.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
#[used]
#[unsafe(link_section = ".init_array")]
static CPU_GATE: unsafe extern "C" fn() = ftql::cpu::gate;

fn main() -> ExitCode {
    #[cfg(all(target_arch = "x86_64", not(target_os = "linux")))]
    // SAFETY: baseline C without arguments; it returns or exits the process.
    unsafe {
        ftql::cpu::gate()
    };
    // A closed pipe (`ftql ... | head`) ends the program quietly with SIGPIPE's status, as other
    // command-line tools do. Rust's runtime ignores SIGPIPE, so `print!` would panic instead.
    #[cfg(unix)]
    // SAFETY: restores the default disposition of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cmd = cli::help::command();
    let matches = cmd.clone().get_matches();
    cli::help::keep_given(&cmd, &matches);
    let args = match cli::Cli::from_arg_matches(&matches) {
        Ok(args) => args,
        Err(e) => e.exit(),
    };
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
