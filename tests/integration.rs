//! The integration tests, one module per file of `tests/`, linked into one binary: each test
//! binary links the whole player (~70 MB stripped), and one per file (37) filled CI's disk.
//! Run one file's tests with `cargo test --all-features --test integration clone_sfm::`.
//! Tests that read their own process's resident memory, or load the machine for a minute,
//! keep their own binaries (`render_memory`, `socket_load`, `soak`: see Cargo.toml).
mod asset_confinement;
mod auto_points;
mod bench_smoke;
mod cli;
mod clone;
mod clone_sfm;
mod common;
// The allocator of the whole binary; its peaks are per thread, so the tests that bound what a
// hostile input allocates run beside the others.
#[path = "common/counting_alloc.rs"]
mod counting_alloc;
mod fap_alloc;
mod fap_props;
mod fap_streams;
mod feature_points;
mod fp_editor;
#[cfg(feature = "fuzzing")]
mod fuzz_corpus;
mod gltf_interchange;
mod golden_ict;
mod golden_posed;
mod gpu;
mod gpu_faults;
mod head_loaders;
mod headless;
mod hidden_backs;
mod high_level;
#[cfg(feature = "fuzzing")]
mod hostile_files;
mod ict_shapes;
mod ict_source;
mod mpeg4_tables;
mod play_window;
mod player_combinations;
mod reclone;
mod say;
mod say_espeak;
mod socket;
mod socket_auth;
mod song_rig;
#[path = "../testkit/mod.rs"]
mod testkit;
mod video_sink;
