//! Exit codes: every error of the library knows the code a program ends with, so a wrapper
//! that holds it passes the code on instead of guessing it.

/// The command line made no sense (unknown flag, bad value, conflicting options).
pub const USAGE: i32 = 2;
/// An input file (stream, head, feature points, FATs) is missing or malformed.
pub const INPUT: i32 = 3;
/// Output could not be written.
pub const OUTPUT: i32 = 4;
/// The GPU failed: a lost device, out of memory, a head or image beyond its limits.
pub const GPU: i32 = 5;
/// The network: cannot listen, connect, or a socket requirement failed.
pub const NETWORK: i32 = 6;
/// No GPU adapter at all; installing Mesa's CPU Vulkan driver fixes it.
pub const NO_ADAPTER: i32 = 7;

/// An error that knows its exit code. Wrappers implement it by asking what they wrap.
pub trait ExitCode {
    fn exit_code(&self) -> i32;
}
