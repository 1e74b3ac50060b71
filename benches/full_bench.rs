//! The full `faplay bench` table on the headless GPU: `cargo bench --bench full_bench`
//! (about a minute in release mode). Prints the table, whose last lines report the 60 fps
//! target as PASS or FAIL; a failed target makes the exit status non-zero.
#[path = "../testkit/mod.rs"]
mod testkit;
use testkit::{BenchOptions, run_bench};

fn main() {
    let gpu = faplay::gpu::Gpu::headless().unwrap_or_else(|e| panic!("{e}"));
    let report = run_bench(&gpu, &BenchOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    println!("{report}");
    if report.meets_target() == Some(false) {
        std::process::exit(1);
    }
}
