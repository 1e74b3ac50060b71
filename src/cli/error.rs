//! The command line's error: a usage problem, a failed write, or a library error with the
//! exit code that error carries (so no wrapper can lose one).

use faplay::exit::{self, ExitCode};

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Arguments that parse but make no sense together.
    #[error("{0}")]
    Usage(String),
    #[error("{file}: {source}")]
    Write {
        file: String,
        source: std::io::Error,
    },
    /// Any library error, as it displays, with its exit code.
    #[error("{message}")]
    Failed { message: String, code: i32 },
}

impl CliError {
    pub fn failed<E: ExitCode + std::fmt::Display>(e: E) -> CliError {
        CliError::Failed {
            code: e.exit_code(),
            message: e.to_string(),
        }
    }

    pub fn write(file: &std::path::Path, source: std::io::Error) -> CliError {
        CliError::Write {
            file: file.display().to_string(),
            source,
        }
    }
}

impl ExitCode for CliError {
    fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) => exit::USAGE,
            CliError::Write { .. } => exit::OUTPUT,
            CliError::Failed { code, .. } => *code,
        }
    }
}

macro_rules! from_library_errors {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for CliError {
            fn from(e: $t) -> CliError {
                CliError::failed(e)
            }
        })*
    };
}

from_library_errors!(
    faplay::rig::RigError,
    faplay::head::HeadError,
    faplay::fap::FapError,
    faplay::xface::FdpError,
    faplay::fat::FatJsonError,
    faplay::gpu::GpuError,
    faplay::player::SocketError,
    faplay::player::AuthError,
    faplay::player::SinkError,
    faplay::player::PlayerError,
    faplay::player::PlayError,
    faplay::player::WavError,
    faplay::speech::SpeechError,
    crate::testkit::BenchError,
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrapped_no_adapter_error_keeps_exit_code_7() {
        let gpu = faplay::gpu::GpuError::NoAdapter("none".into());
        let player = faplay::player::PlayerError::render(gpu);
        assert_eq!(CliError::from(player).exit_code(), exit::NO_ADAPTER);
        let bench = crate::testkit::BenchError::Gpu(faplay::gpu::GpuError::NoAdapter("x".into()));
        assert_eq!(CliError::from(bench).exit_code(), exit::NO_ADAPTER);
    }

    #[test]
    fn a_bench_input_error_exits_3() {
        let e = crate::testkit::BenchError::Options("missing model".into());
        assert_eq!(CliError::from(e).exit_code(), exit::INPUT);
    }
}
