//! Song and ICT-FaceKit compared as clone sources (the table `faplay bench clone` prints under
//! "Sources compared"), alone: `cargo run --release --example compare_sources [-- --quick]`.
//! Reads `../shared` for the ICT identities when it is there.

#[path = "../testkit/mod.rs"]
#[allow(dead_code)]
mod testkit;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let song = testkit::song_with_nose_bottom()?;
    let ict = faplay::rig::load_rig(
        &faplay::rig::RigRequest {
            head: Some(
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/assets/ict-facekit/generic_neutral_mesh.obj"
                )
                .into(),
            ),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )?;
    let report = testkit::run_source_comparison(
        &song,
        &ict,
        std::path::Path::new(testkit::DEFAULT_SHARED),
        quick,
        Default::default(),
    )?;
    print!("{report}");
    Ok(())
}
