//! Speech to FAPs: phone timings (from a TTS program or a file) → visemes → coarticulated
//! low-level FAP frames.
mod coarticulate;
mod ipa_arpabet;
mod phone_viseme;
mod read_phones;
mod run_tts;
mod speech_error;
mod spread_phones;

pub use coarticulate::{Coarticulation, fap_stream_from_visemes};
pub use ipa_arpabet::ipa_to_arpabet;
pub use phone_viseme::{PhoneViseme, VisemeSegment, phone_viseme, visemes_from_phones};
pub use read_phones::{Phone, PhoneFormat, Timing, detect_format, read_phones, read_phones_file};
pub use run_tts::{
    Speech, espeak_available, festival_available, say_with_espeak, say_with_festival,
};
pub use speech_error::SpeechError;
pub use spread_phones::{spread_phones, voiced_stretches};
