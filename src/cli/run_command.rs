//! The command line: clap parses raw arguments into one typed struct per command; each
//! command validates and loads everything before it runs (nothing past that reads raw
//! arguments).

use super::error::CliError;
use super::{
    cmd_bench, cmd_clone, cmd_fp, cmd_info, cmd_play, cmd_pose, cmd_render, cmd_say, cmd_send,
};
use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "faplay",
    version,
    about = "MPEG-4 face animation: play FAP streams on any head"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe a .fap stream or a head (meshes, feature points, FAPU, FATs). No FILE: the bundled head.
    Info(cmd_info::InfoArgs),
    /// Write the head posed for one frame (and/or explicit FAP values) as OBJ.
    Pose(cmd_pose::PoseArgs),
    /// Render a stream offscreen to numbered PNG frames and/or a video; or live input (--listen).
    Render(cmd_render::RenderArgs),
    /// Play a stream in a window in real time (no stream: the neutral face), or live with --listen.
    Play(cmd_play::PlayArgs),
    /// Make the head talk: TEXT (spoken by festival) or phone timings → a .fap, its sound, a
    /// video with the sound.
    Say(cmd_say::SayArgs),
    /// Measure the player, cloning, speech to video, or the socket under load.
    Bench(cmd_bench::BenchArgs),
    /// Clone FATs from a source head (default: the bundled Song) onto --head.
    Clone(cmd_clone::CloneArgs),
    /// Write a head's FATs (bundled, FDP, FAT JSON, morphs or cloned) as OUT.gltf/.glb morph
    /// targets or OUT.json.
    Export(cmd_clone::ExportArgs),
    /// Send a .fap stream to a listening faplay, paced at its frame rate.
    Send(cmd_send::SendArgs),
    /// A head's MPEG-4 feature points in a window (click to place, drag to move, the head
    /// re-cloned live from them; saves the sidecar), or --auto to place them and write
    /// HEAD.fp.json.
    Fp(cmd_fp::FpArgs),
}

/// Runs one command; warnings go to `warn`.
pub fn run(cli: Cli, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    match cli.command {
        Command::Info(args) => cmd_info::run(args, warn),
        Command::Pose(args) => cmd_pose::run(args, warn),
        Command::Render(args) => cmd_render::run(args, warn),
        Command::Play(args) => cmd_play::run(args, warn),
        Command::Say(args) => cmd_say::run(args, warn),
        Command::Bench(args) => cmd_bench::run(args),
        Command::Clone(args) => cmd_clone::run_clone(args, warn),
        Command::Export(args) => cmd_clone::run_export(args, warn),
        Command::Send(args) => cmd_send::run(args, warn),
        Command::Fp(args) => cmd_fp::run(args, warn),
    }
}
