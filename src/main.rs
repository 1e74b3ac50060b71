//! faplay's command line. Errors become exit codes here, and only here.

use clap::Parser;
use faplay::cli::{Cli, Config, run};

fn main() {
    let cli = Cli::parse();
    let code = match Config::from_cli(cli)
        .and_then(|config| run(config, &mut |w| eprintln!("warning: {w}")))
    {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}
