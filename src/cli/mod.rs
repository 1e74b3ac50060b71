//! The `faplay` program: typed arguments, one file per command, errors to exit codes.
mod cmd_bench;
mod cmd_clone;
mod cmd_fp;
mod cmd_info;
mod cmd_play;
mod cmd_pose;
mod cmd_render;
mod cmd_say;
mod cmd_send;
mod describe;
mod describe_points;
mod error;
mod interrupt;
mod load;
mod parse_value;
mod progress_bar;
mod run_command;
mod shared_args;

pub use run_command::{Cli, run};
