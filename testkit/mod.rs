//! Fixtures and measurement harnesses that only tests and benchmarks use: subdivided and
//! warped heads, the Surrey Face Model, socket-load clients, the cloning-fidelity cases and
//! the player benchmark. Never part of the library: the `faplay` program (for `faplay bench`)
//! and the tests and benches that need it compile it in with
//! `#[path = "../testkit/mod.rs"] mod testkit;`.
#![allow(dead_code, unused_imports)]
mod bench_clone;
mod bench_player;
mod bench_reclone;
mod bench_socket;
mod bench_talk;
pub mod bench_tears;
pub mod load_sfm;
mod pose_threads;
mod socket_load;
mod subdivide_head;
mod table;
mod warp_head;

pub use bench_clone::{
    CaseReport, CloneBenchOptions, CloneBenchReport, ComboScore, FapScore, FidelityCase, SpeedRow,
    Truth, combinations, run_case, run_clone_bench, score_case, skin_faps, song_with_nose_bottom,
    source_motion, time_clone, value_moving, warped_case,
};
pub use bench_player::{
    BenchError, BenchOptions, MIN_RENDER_FRAMES, RENDER_BUDGET, WARMUP_FRAMES, run_bench,
};
pub use bench_reclone::{RecloneBench, RecloneEdit, bench_reclone};
pub use bench_socket::{SocketBench, bench_socket};
pub use bench_talk::{TALK_TEXT, TalkBench, bench_talk};
pub use load_sfm::{
    BasisOrder, SFM_FEATURE_POINTS_JSON, SFM_MESH, SfmError, SfmModel, read_sfm_blendshapes,
    sfm_blendshapes_from_bytes, sfm_feature_points,
};
pub use pose_threads::pose_threads;
pub use socket_load::{
    LoadOptions, LoadReport, Manner, RSS_SLACK_KIB, SenderResult, per_client_bound_kib, rss_kib,
    sender_frame, socket_load,
};
pub use subdivide_head::subdivide_rig;
pub use table::{BenchReport, GpuTiming, HeadResult, TARGET_FPS, core_count, cpu_model};
pub use warp_head::{Origin, Warp, WarpKind, WarpedHead, warp_head};
