//! Errors of the command line, each with the exit code `main` maps it to.

use crate::{fap, fat, head, rig, xface};

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Arguments that parse but make no sense together.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Rig(#[from] rig::RigError),
    #[error(transparent)]
    Head(#[from] head::HeadError),
    #[error(transparent)]
    Stream(#[from] fap::FapError),
    #[error(transparent)]
    Fdp(#[from] xface::FdpError),
    #[error(transparent)]
    Fat(#[from] fat::FatJsonError),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    #[error(transparent)]
    Socket(#[from] crate::player::SocketError),
    #[error(transparent)]
    Bench(#[from] crate::bench::BenchError),
    #[error(transparent)]
    Play(#[from] crate::player::PlayError),
    #[error(transparent)]
    Render(#[from] crate::player::RenderError),
    #[error("{file}: {source}")]
    Write {
        file: String,
        source: std::io::Error,
    },
}

impl CliError {
    /// 2: the command line; 3: an input file; 4: writing output; 5: the GPU failed (device
    /// lost, out of memory, a head too large for it); 6: the network; 7: no GPU adapter at
    /// all, which installing Mesa's CPU driver fixes (a script can tell it from a real fault).
    pub fn exit_code(&self) -> i32 {
        if self.is_no_adapter() {
            return 7;
        }
        match self {
            CliError::Usage(_) => 2,
            CliError::Write { .. } | CliError::Render(crate::player::RenderError::Output(_)) => 4,
            CliError::Gpu(_) | CliError::Render(_) => 5,
            CliError::Socket(_) | CliError::Bench(crate::bench::BenchError::SocketLoad(_)) => 6,
            CliError::Bench(_) => 5,
            CliError::Play(crate::player::PlayError::NoDisplay { .. }) => 2,
            CliError::Play(_) => 5,
            _ => 3,
        }
    }

    fn is_no_adapter(&self) -> bool {
        use crate::bench::BenchError;
        use crate::gpu::GpuError::NoAdapter;
        use crate::player::{PlayError, RenderError};
        matches!(
            self,
            CliError::Gpu(NoAdapter(_))
                | CliError::Render(RenderError::Gpu(NoAdapter(_)))
                | CliError::Bench(BenchError::Gpu(NoAdapter(_)))
                | CliError::Bench(BenchError::Live(RenderError::Gpu(NoAdapter(_))))
                | CliError::Play(PlayError::NoAdapter(_))
                | CliError::Play(PlayError::Gpu(NoAdapter(_)))
        )
    }
}
