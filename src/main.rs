//! The `faplay` program. Errors become exit codes here, and only here.
mod cli;
#[path = "../testkit/mod.rs"]
mod testkit;

use clap::Parser;
use faplay::exit::{self, ExitCode};

fn main() {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            eprintln!("{}", one_line(&e));
            std::process::exit(exit::USAGE);
        }
    };
    let code = match cli::run(args, &mut |w| eprintln!("warning: {w}")) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}

/// clap's message on one line, as every other error of faplay is (scripts read one line):
/// its usage lines and the "--help" hint are dropped, the rest joined.
fn one_line(e: &clap::Error) -> String {
    let text = e.to_string();
    let parts: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    parts.join(" ")
}
