//! FAP streams: frames, the `.fap` text decoder and encoder, timelines.
mod decode_json;
mod decode_text;
mod encode_text;
mod error;
mod expand_high_level;
mod frame;
mod timeline;

pub use decode_json::{JsonFrame, decode_json_line};
pub use decode_text::{FapDecoder, MAX_LINE_LEN, decode_all, read_fap_file};
pub use encode_text::{write_fap, write_frame, write_header};
pub use error::{FapError, FapErrorKind};
pub use expand_high_level::{
    EXPRESSION_NAMES, EXPRESSIONS, FapValues, HighLevel, HighLevelError, VISEME_NAMES,
    VISEME_RECORDS, VISEMES, expressions_from_fap, visemes_from_fdb,
};
pub use frame::{Expression, FapFrame, FapHeader, FapMask, FapStream, Viseme};
pub use timeline::{DEFAULT_FPS, MaskedPolicy, Timeline, mirror_lips, resolve, resolve_with};
