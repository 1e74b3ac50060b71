//! Speech to FAPs: phone timings (from a TTS program or a file) → visemes → coarticulated
//! low-level FAP frames.
mod coarticulate;
mod phone_viseme;
mod read_phones;
mod run_tts;
mod speech_error;

pub use coarticulate::{Coarticulation, fap_stream_from_visemes};
pub use phone_viseme::{PhoneViseme, VisemeSegment, phone_viseme, visemes_from_phones};
pub use read_phones::{Phone, PhoneFormat, Timing, detect_format, read_phones, read_phones_file};
pub use run_tts::{Speech, festival_available, say_with_festival};
pub use speech_error::SpeechError;
