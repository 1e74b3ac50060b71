//! The one error type of the FAP module: where (source, line) and what was expected.

use std::{error::Error, fmt, io};

/// A decoding failure, displayed as `source:line: message` (`source: message` when no line
/// applies, e.g. the file would not open).
#[derive(Debug)]
pub struct FapError {
    /// File path or stream name given to the decoder.
    pub source: String,
    /// 1-based line number; 0 when the failure is not tied to a line.
    pub line: usize,
    pub kind: FapErrorKind,
}

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum FapErrorKind {
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
    #[error("line is longer than {limit} bytes")]
    LineTooLong { limit: usize },
    #[error("mask line has {found} flags, expected 68")]
    MaskFlagCount { found: usize },
    #[error("mask flag {token:?} (FAP {fap}) is not 0 or 1")]
    MaskToken { fap: usize, token: String },
    #[error(
        "value line has {found} values after the frame number, expected {expected} for the mask \
         ({flags} flags set; FAP 1 takes 4 values, FAP 2 takes 6)"
    )]
    ValueCount {
        expected: usize,
        found: usize,
        flags: usize,
    },
    #[error("frame number {token:?} is not an integer")]
    FrameNumber { token: String },
    #[error("value {token:?} for {what} is not a number")]
    NotNumeric { what: String, token: String },
    #[error("value {token:?} for {what} is not finite")]
    NonFinite { what: String, token: String },
    #[error("truncated frame: the mask on line {mask_line} has no value line before end of input")]
    Truncated { mask_line: usize },
    #[error("bad header: {0}")]
    BadHeader(String),
}

impl fmt::Display for FapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.source, self.kind)
        } else {
            write!(f, "{}:{}: {}", self.source, self.line, self.kind)
        }
    }
}

// The message already includes the kind's text, so chaining it as `source()` would print it
// twice in anyhow-style reports; only the underlying I/O error is exposed.
impl Error for FapError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match &self.kind {
            FapErrorKind::Io(e) => e.source(),
            _ => None,
        }
    }
}

impl crate::exit::ExitCode for FapError {
    /// Always a problem with an input file.
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}
