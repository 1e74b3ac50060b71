//! Regenerates `assets/ict-facekit/ict_arkit_shapes.bin`, the bundled ICT source's shapes:
//! every ICT-FaceKit expression shape `faplay::rig::ICT_FAPS` uses, in faplay's compact shape
//! file (`faplay::fat::read_shapes`).
//!
//! `cargo run --example pack_ict_shapes -- /work/shared/data/ict-facekit/shapes` (a folder of
//! `NAME.delta.gz`: gzip text, `#` comment lines, then `index dx dy dz` per moved vertex of
//! `generic_neutral_mesh.obj`; ICT-VGL/ICT-FaceKit `FaceXModel/` @
//! da5f95a607f5e6b37755b38d3385d7f2853732e5, MIT, shape − neutral). Needs `gzip`. Only this
//! regeneration reads that folder; faplay embeds the committed file.
//!
//! NOTE: a vertex is kept when it moves more than 1/1000 of its shape's largest motion. What
//! is dropped is below a thousandth of the motion (≤ 0.004 units on jawOpen, whose lips move
//! 4.2): a step far under anything the tear metrics or a render can see, and it halves the
//! file. Components are then quantized to 16 bits of the shape's largest one.

use faplay::fat::{ShapeDelta, Shapes, read_shapes, shapes_to_bytes};
use glam::Vec3;
use std::path::{Path, PathBuf};

const KEEP: f32 = 1e-3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .ok_or("usage: pack_ict_shapes DIR (with NAME.delta.gz)")?;
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/ict-facekit");
    let head = faplay::head::load_head(&assets.join("generic_neutral_mesh.obj"))?.head;
    let vertex_count = head.meshes[0].positions.len() as u32;
    let mut shapes = Vec::new();
    for name in faplay::rig::ict_shape_names() {
        let path = dir.join(format!("{name}.delta.gz"));
        let out = std::process::Command::new("gzip")
            .arg("-dc")
            .arg(&path)
            .output()?;
        if !out.status.success() {
            return Err(format!("{}: gzip failed", path.display()).into());
        }
        let text = String::from_utf8(out.stdout)?;
        let mut moved: Vec<(u32, Vec3)> = Vec::new();
        for (k, line) in text.lines().enumerate() {
            if line.starts_with('#') || line.trim().is_empty() {
                continue;
            }
            let w: Vec<&str> = line.split_whitespace().collect();
            let bad = || {
                format!(
                    "{}: line {}: expected `index dx dy dz`",
                    path.display(),
                    k + 1
                )
            };
            if w.len() != 4 {
                return Err(bad().into());
            }
            let v: u32 = w[0].parse().map_err(|_| bad())?;
            let d: Vec<f32> = w[1..]
                .iter()
                .map(|x| x.parse::<f32>())
                .collect::<Result<_, _>>()
                .map_err(|_| bad())?;
            if v >= vertex_count {
                return Err(format!("{}: vertex {v} of {vertex_count}", path.display()).into());
            }
            moved.push((v, Vec3::new(d[0], d[1], d[2])));
        }
        moved.sort_by_key(|m| m.0);
        let largest = moved.iter().map(|m| m.1.length()).fold(0.0, f32::max);
        let (vertices, displacements): (Vec<u32>, Vec<Vec3>) = moved
            .into_iter()
            .filter(|m| m.1.length() > KEEP * largest)
            .unzip();
        println!(
            "{name}: {} vertices kept, largest motion {largest:.3}",
            vertices.len()
        );
        shapes.push(ShapeDelta {
            name: name.to_string(),
            vertices,
            displacements,
        });
    }
    let shapes = Shapes {
        vertex_count,
        shapes,
    };
    let bytes = shapes_to_bytes(&shapes);
    // What faplay will read: check it before writing.
    read_shapes(&bytes, "packed")?;
    let out = assets.join("ict_arkit_shapes.bin");
    std::fs::write(&out, &bytes)?;
    println!("{}: {} bytes", out.display(), bytes.len());
    Ok(())
}
