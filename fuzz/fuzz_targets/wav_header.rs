#![no_main]
// The body lives in faplay::fuzz_entry so tests/fuzz_corpus.rs replays the same code.
libfuzzer_sys::fuzz_target!(|data: &[u8]| faplay::fuzz_entry::wav_header(data));
