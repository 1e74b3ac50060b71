//! Speed of surface distances on a dense head: `cargo bench --bench fast_marching_speed`
//! (release mode). Prints each measurement; its checks are PASS/FAIL lines, and a failed one
//! makes the exit status non-zero. It has no timing targets (machines vary): the checks are
//! that the fast-marching rows cover every vertex.

#[path = "../testkit/mod.rs"]
mod testkit;
use faplay::clone::{CloneOptions, Distance, clone_fat};
use faplay::geometry::{EdgeGraph, FastMarching};
use faplay::head::{Head, SurfacePoint};
use std::time::Instant;

/// This thread's seconds on a CPU (Linux schedstat; NaN elsewhere): on a shared machine wall
/// time also counts the waits for a core.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Wall-clock seconds of `f`, and this thread's CPU seconds (all of it with one thread).
fn timed<T>(f: impl FnOnce() -> T) -> (T, String) {
    let (clock, cpu) = (Instant::now(), thread_cpu_seconds());
    let out = f();
    let took = format!(
        "{:.3} s wall, {:.3} s on this thread's CPU",
        clock.elapsed().as_secs_f64(),
        thread_cpu_seconds() - cpu
    );
    (out, took)
}

fn dense_song() -> faplay::rig::Rig {
    let song = faplay::rig::song(Default::default()).unwrap();
    testkit::subdivide_rig(&song, 250_000)
}

/// One check's PASS/FAIL line; returns whether it passed.
fn report(pass: bool, what: &str) -> bool {
    println!("{} {what}", if pass { "PASS" } else { "FAIL" });
    pass
}

fn main() {
    let ok = surface_distance_rows_on_a_dense_head();
    clone_fat_on_a_dense_head();
    std::process::exit(if ok { 0 } else { 1 });
}

fn surface_distance_rows_on_a_dense_head() -> bool {
    let mut ok = true;
    let dense = dense_song();
    let skin = &dense.head.meshes[dense.skin];
    let positions = skin.head_positions();
    // The skin's feature points, then points spread over the skin up to 80 rows.
    let mut points: Vec<SurfacePoint> = dense
        .feature_points
        .points
        .values()
        .filter(|sp| sp.mesh == dense.skin)
        .copied()
        .collect();
    let step = skin.triangles.len() / 80;
    let mut t = 0;
    while points.len() < 80 {
        points.push(SurfacePoint {
            mesh: dense.skin,
            triangle: t as u32,
            barycentric: [0.2, 0.3, 0.5],
        });
        t += step;
    }
    println!(
        "skin: {} vertices, {} triangles; {} rows, no cutoff",
        skin.positions.len(),
        skin.triangles.len(),
        points.len()
    );
    let (fm, took) = timed(|| FastMarching::new(&positions, &skin.triangles));
    println!("  rings: {took}");
    for threads in [1, 2] {
        let (rows, took) =
            timed(|| fm.rows_from(skin, &positions, &points, f32::INFINITY, threads));
        println!("  fast marching, {threads} thread(s): {took}");
        ok &= report(
            rows.iter().all(|r| r.len() == positions.len()),
            &format!("fast marching, {threads} thread(s): every row covers every vertex"),
        );
    }
    let (_, took) = timed(|| {
        let graph = EdgeGraph::new(&positions, &skin.triangles);
        for sp in &points {
            std::hint::black_box(graph.distances_from(skin, &positions, sp, f32::INFINITY));
        }
    });
    println!("  edge paths (before), 1 thread: {took}");
    ok
}

fn clone_fat_on_a_dense_head() {
    let dense = dense_song();
    let skin = &dense.head.meshes[dense.skin];
    // The whole clone, Song's dense skin onto itself: both skins need rows.
    let mut fp = dense.feature_points.clone();
    fp.points.retain(|_, sp| sp.mesh == dense.skin);
    fp.points.values_mut().for_each(|sp| sp.mesh = 0);
    fp.anchors.clear();
    fp.declared_fapu = Some(dense.fat.fapu);
    let target = Head {
        source: "dense target".into(),
        meshes: vec![skin.clone()],
    };
    for distance in [Distance::Euclidean, Distance::Surface] {
        let options = CloneOptions {
            distance,
            ..Default::default()
        };
        let (report, took) = timed(|| {
            clone_fat(
                &dense.clone_source(),
                &target,
                &fp,
                &options,
                &faplay::progress::no_progress,
            )
            .unwrap()
            .1
        });
        println!(
            "  clone_fat, {distance:?} distance ({} pairs, {} skin vertices): {took}",
            report.pairs.len(),
            skin.positions.len()
        );
    }
}
