//! `faplay bench`: GPU and CPU deformation, render + readback and PNG timings on two heads.
mod bench_player;
mod bench_socket;
mod pose_threads;
mod socket_load;
mod subdivide_head;
mod table;

pub use bench_player::{
    BenchError, BenchOptions, MIN_RENDER_FRAMES, RENDER_BUDGET, WARMUP_FRAMES, run_bench,
};
pub use bench_socket::{SocketBench, bench_socket};
pub use pose_threads::pose_threads;
pub use socket_load::{
    LoadOptions, LoadReport, Manner, RSS_SLACK_KIB, SenderResult, per_client_bound_kib, rss_kib,
    sender_frame, socket_load,
};
pub use subdivide_head::subdivide_rig;
pub use table::{BenchReport, GpuTiming, HeadResult, TARGET_FPS, core_count, cpu_model};
