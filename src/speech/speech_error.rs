//! Errors of the speech room, each naming the file and line, or the missing program.

#[derive(Debug, thiserror::Error)]
pub enum SpeechError {
    #[error("{file}:{line}: {message}")]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: {message}")]
    File { file: String, message: String },
    /// A TTS program is not installed.
    #[error("{0}")]
    Missing(String),
    #[error("{program} failed: {message}")]
    Program { program: String, message: String },
}

impl crate::exit::ExitCode for SpeechError {
    fn exit_code(&self) -> i32 {
        match self {
            SpeechError::Syntax { .. } | SpeechError::File { .. } => crate::exit::INPUT,
            // As for a missing ffmpeg behind --video: the command cannot run as asked.
            SpeechError::Missing(_) => crate::exit::USAGE,
            SpeechError::Program { .. } => crate::exit::INPUT,
        }
    }
}
