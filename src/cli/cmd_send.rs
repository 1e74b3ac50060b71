//! `faplay send`: a `.fap` file paced at its frame rate to a listening faplay.

use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::parse_value;
use clap::Args;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SendArgs {
    #[arg(value_name = "STREAM.fap")]
    pub stream: PathBuf,
    /// PORT or HOST:PORT of `faplay render --listen` / `faplay play --listen`.
    #[arg(long, value_name = "ADDR", value_parser = parse_value::address)]
    pub to: SocketAddr,
    /// Start over at the end, until interrupted.
    #[arg(long = "loop")]
    pub looped: bool,
    /// Pace at this rate instead of the stream's.
    #[arg(long, value_name = "N", value_parser = parse_value::fps)]
    pub fps: Option<f32>,
    /// Authenticate with the token on FILE's first line (the listener's --token-file).
    /// Default: $FAPLAY_TOKEN if set, else none.
    #[arg(long, value_name = "FILE")]
    pub token_file: Option<PathBuf>,
}

pub fn run(args: SendArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    let stream = faplay::fap::read_fap_file(&args.stream)?;
    let token = faplay::player::AuthToken::from_file_or_env(args.token_file.as_deref())?;
    let stop = interrupt_flag();
    let r = faplay::player::send_stream(
        &stream,
        args.to,
        args.fps,
        args.looped,
        token.as_ref(),
        &stop,
    )?;
    for line in &r.replies {
        warn(&format!("{}: {line}", args.to));
    }
    eprintln!(
        "sent {} frames of {} to {}",
        r.frames,
        args.stream.display(),
        args.to
    );
    Ok(())
}
