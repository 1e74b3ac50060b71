//! Song and ICT-FaceKit compared as clone sources (the table `faplay bench clone` prints under
//! "Sources compared"), alone: `cargo run --release --example compare_sources [-- --quick]
//! [--data DIR]`, DIR holding `ict-facekit/identities/` (without it: no identities).

#[path = "../testkit/mod.rs"]
#[allow(dead_code)]
mod testkit;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let data = args
        .iter()
        .position(|a| a == "--data")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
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
    let report =
        testkit::run_source_comparison(&song, &ict, data.as_deref(), quick, Default::default())?;
    print!("{report}");
    Ok(())
}
