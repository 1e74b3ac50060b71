//! Fixtures and measurement harnesses that only tests and benchmarks use: subdivided and
//! warped heads, the Surrey Face Model, socket-load clients, the cloning-fidelity cases and
//! the player benchmark. Never part of the library: the `faplay` program (for `faplay bench`)
//! and the tests and benches that need it compile it in with
//! `#[path = "../testkit/mod.rs"] mod testkit;`.
#![allow(dead_code, unused_imports)]
mod bench_clone;
#[cfg(feature = "auto-points")]
mod bench_fp;
#[cfg(feature = "auto-points")]
mod bench_fp_sources;
mod bench_passes;
mod bench_peer;
mod bench_player;
mod bench_reclone;
mod bench_soak;
mod bench_socket;
mod bench_talk;
pub mod bench_tears;
mod ict_identity_case;
pub mod load_sfm;
mod pose_threads;
mod socket_load;
mod subdivide_head;
mod table;
mod warp_head;

pub use bench_clone::{
    ALL_PARTS, CaseReport, CloneBenchOptions, CloneBenchReport, ComboScore, FapScore, FidelityCase,
    Landing, SpeedRow, Truth, combinations, fidelity_cases, ict_identity_cases, landing, run_case,
    run_clone_bench, run_source_comparison, score_case, score_clone_with, skin_faps,
    song_with_nose_bottom, source_motion, time_clone, value_moving, warped_case,
};
#[cfg(feature = "auto-points")]
pub use bench_fp::{
    CloneFpRow, FpBenchReport, FpCase, FpCaseReport, GROUPS, clone_with_auto_points, fp_cases,
    group_of, run_fp_bench, run_fp_case, stylise,
};
#[cfg(feature = "auto-points")]
pub use bench_fp_sources::{SourceComparison, SourceErrors, compare_sources};
pub use bench_passes::{PassTimes, measure_passes};
pub use bench_peer::{PeerComparison, PeerResult, run_peer};
pub use bench_player::{
    BenchError, BenchOptions, MIN_RENDER_FRAMES, RENDER_BUDGET, WARMUP_FRAMES, run_bench,
};
pub use bench_reclone::{RecloneBench, RecloneEdit, bench_reclone};
pub use bench_soak::{
    SOAK_HANDLE_SLACK, SOAK_RSS_SLACK_KIB, Sample, SoakOptions, SoakReport, sample_process, soak,
};
pub use bench_socket::{SocketBench, bench_socket};
pub use bench_talk::{TALK_TEXT, TalkBench, bench_talk};
pub use load_sfm::{
    BasisOrder, SFM_FEATURE_POINTS_JSON, SFM_MESH, SfmError, SfmModel, read_sfm_blendshapes,
    sfm_blendshapes_from_bytes, sfm_feature_points,
};
pub use pose_threads::pose_threads;
pub use socket_load::{
    DriveReport, LOAD_TOKEN, LoadOptions, LoadReport, Manner, RSS_SLACK_KIB, SenderResult,
    drive_load, per_client_bound_kib, rss_kib, sender_frame, socket_load,
};
pub use subdivide_head::subdivide_rig;
pub use table::{BenchReport, GpuTiming, HeadResult, TARGET_FPS, core_count, cpu_model};
pub use warp_head::{Origin, Warp, WarpKind, WarpedHead, warp_head};
