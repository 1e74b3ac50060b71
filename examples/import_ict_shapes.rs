//! Regenerates `assets/ict-facekit/ict_shapes.fat.json`: ICT-FaceKit's five authored ARKit
//! shapes as a faplay FAT for the shipped neutral head, one FAP each.
//!
//! `cargo run --example import_ict_shapes -- /work/shared/data/ict-facekit` (any folder with
//! `jawOpen.obj`, `mouthSmile_L.obj`, `mouthFunnel.obj`, `eyeBlink_L.obj`, `browInnerUp_L.obj`
//! from ICT-VGL/ICT-FaceKit `FaceXModel/` @ da5f95a607f5e6b37755b38d3385d7f2853732e5, MIT). Only
//! this regeneration reads that folder; tests use the committed JSON.
//!
//! Each shape is the displacement at FAP value `A` (its amplitude, `AMPLITUDE_RULE` below), so
//! the table entry is `(shape − neutral) / (A · FAPU(fap))` (model units per FAPU), kept for
//! vertices that move more than 1e-6 units and rounded to 6 significant digits.

use faplay::fat::{FaceDefMesh, Fat, fat_to_json};
use faplay::head::{load_head, read_feature_points, sidecar_path};
use faplay::mpeg4;
use std::path::{Path, PathBuf};

/// ARKit shape → FAP, and how its amplitude is chosen (README of assets/ict-facekit explains).
const SHAPES: [(&str, u8, Amplitude); 5] = [
    ("jawOpen", 3, Amplitude::FeaturePoint),
    ("mouthSmile_L", 12, Amplitude::FeaturePoint),
    ("mouthFunnel", 16, Amplitude::FeaturePoint),
    ("eyeBlink_L", 19, Amplitude::Fixed(1024.0)),
    ("browInnerUp_L", 31, Amplitude::FeaturePoint),
];

#[derive(Clone, Copy)]
enum Amplitude {
    /// MPEG-4's own meaning of a FAP value: `F` moves the FAP's feature point by `F` FAPU along
    /// the FAP's positive direction. `A` is the shape's motion of that point along it, in FAPU.
    FeaturePoint,
    /// A given value: a full blink closes the eye, which is IRISD0 = 1024 IRISDU by the FAPU's
    /// definition (and ICT's 3.1 sits on the iris, which a blink does not move).
    Fixed(f32),
}

/// Movement below this (model units) is the OBJ's print rounding, not motion.
const MOVES: f32 = 1e-6;

fn round6(x: f32) -> f32 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = (x.abs() as f64).log10().floor() as i32;
    let s = 10f64.powi(5 - e);
    ((x as f64 * s).round() / s) as f32
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .ok_or("usage: import_ict_shapes DIR (with jawOpen.obj ...)")?;
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/ict-facekit");
    let head_path = assets.join("generic_neutral_mesh.obj");
    let head = load_head(&head_path)?.head;
    let fp = read_feature_points(&sidecar_path(&head_path), &head)?.points;
    let fapu = fp.computed_fapu(&head)?;
    let mut meshes = Vec::new();
    for (name, fap, amplitude) in SHAPES {
        let info = mpeg4::fap(fap).ok_or("FAP table")?;
        let shape = load_head(&dir.join(format!("{name}.obj")))?.head;
        if shape.meshes.len() != head.meshes.len()
            || shape.meshes[0].positions.len() != head.meshes[0].positions.len()
        {
            return Err(format!("{name}.obj: not the neutral head's topology").into());
        }
        let (neutral, posed) = (&head.meshes[0].positions, &shape.meshes[0].positions);
        let d: Vec<glam::Vec3> = posed.iter().zip(neutral).map(|(s, n)| *s - *n).collect();
        let unit = fapu.for_fap(fap);
        let a = match amplitude {
            Amplitude::Fixed(a) => a,
            Amplitude::FeaturePoint => {
                let label = info.feature_points[0];
                let sp = fp.points[&faplay::head::Label::parse(label).ok_or("label")?];
                let moved = sp.locate(&d, &head.meshes[0].triangles);
                let dir = glam::Vec3::from(info.direction).normalize();
                // FAP values are integers in streams: an integer amplitude reads back exactly.
                (moved.dot(dir) / unit).round()
            }
        };
        if a.is_nan() || a <= 0.0 {
            return Err(format!("{name}: FAP {fap}'s point does not move its way").into());
        }
        let (vertices, displacements): (Vec<u32>, Vec<glam::Vec3>) = d
            .iter()
            .enumerate()
            .filter(|(_, v)| v.length() > MOVES)
            .map(|(i, v)| {
                (
                    i as u32,
                    glam::Vec3::from((*v / (a * unit)).to_array().map(round6)),
                )
            })
            .unzip();
        println!(
            "{name} -> FAP {fap} {}: amplitude {a}, {} vertices, largest shape motion {:.4}",
            info.name,
            vertices.len(),
            d.iter().map(|v| v.length()).fold(0.0, f32::max)
        );
        meshes.push(FaceDefMesh {
            fap,
            mesh: 0,
            interval_borders: Vec::new(),
            vertices,
            displacements,
        });
    }
    let fat = Fat {
        fapu,
        meshes,
        transforms: Vec::new(),
    };
    let out = assets.join("ict_shapes.fat.json");
    std::fs::write(&out, fat_to_json(&fat, &head))?;
    println!("{}: FAPU {fapu}", out.display());
    Ok(())
}
