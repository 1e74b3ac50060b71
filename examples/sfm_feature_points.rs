//! Regenerates `assets/eos-sfm/sfm_shape_3448.fp.json`, the Surrey Face Model's MPEG-4 feature
//! points, from the iBUG-68 map `assets/eos-sfm/ibug_to_sfm.txt` and the model's mean shape:
//! `cargo run --example sfm_feature_points`. The mapping is the one ICT-FaceKit uses
//! (`assets/ict-facekit/README.md`) and is written down in `assets/eos-sfm/README.md`.
//!
//! Points are stored as surface points (triangle + barycentric) so that they follow every
//! identity: the SFM's topology is fixed.

#[path = "../testkit/mod.rs"]
mod testkit;
use faplay::head::{SurfacePoint, closest_point_on_head};
use glam::Vec3;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use testkit::{SFM_MESH, SfmModel};

/// MPEG-4 label → 1-based iBUG landmark (ICT's table, 0-based there, plus 1).
const FROM_IBUG: [(&str, u32); 29] = [
    ("2.1", 9),
    ("2.2", 63),
    ("2.3", 67),
    ("2.6", 64),
    ("2.7", 62),
    ("2.8", 66),
    ("2.9", 68),
    ("3.7", 46),
    ("3.11", 43),
    ("3.8", 40),
    ("3.12", 37),
    ("4.1", 23),
    ("4.2", 22),
    ("4.3", 25),
    ("4.4", 20),
    ("4.5", 27),
    ("4.6", 18),
    ("8.1", 52),
    ("8.2", 58),
    ("8.3", 55),
    ("8.4", 49),
    ("8.5", 53),
    ("8.6", 51),
    ("8.7", 56),
    ("8.8", 60),
    ("9.1", 36),
    ("9.2", 32),
    ("9.3", 31),
    ("9.15", 34),
];

/// Jaw points on iBUG's contour (landmarks 3, 6, 12, 15), which `ibug_to_sfm.txt` leaves out
/// (eos fits contours separately). Chosen from `sfm_model_contours.json`: the contour vertex
/// at the relative height (chin 0, outer eye corners 1) that ICT's landmarks have: 0.646 for
/// 3 and 15 (y ≈ −6 mm: vertices 363 / 780), 0.124 for 6 and 12 (y ≈ −66 mm: 11 / 454).
const JAW: [(&str, u32); 4] = [("2.11", 454), ("2.12", 11), ("2.13", 780), ("2.14", 363)];

/// Midpoints of landmark pairs, snapped: the eyelid centres (3.1/3.2 upper, 3.3/3.4 lower).
const EYELIDS: [(&str, [u32; 2]); 4] = [
    ("3.1", [44, 45]),
    ("3.2", [38, 39]),
    ("3.3", [47, 48]),
    ("3.4", [41, 42]),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/eos-sfm");
    let model = SfmModel::read(&dir.join("sfm_shape_3448.bin"))?;
    let head = model.head(&model.mean)?;
    let ibug = read_ibug_map(&std::fs::read_to_string(dir.join("ibug_to_sfm.txt"))?)?;
    let vertex = |l: u32| -> Result<u32, String> {
        ibug.get(&l)
            .copied()
            .ok_or_else(|| format!("ibug_to_sfm.txt has no landmark {l}"))
    };
    let at = |v: u32| model.mean[v as usize];
    let mut out: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    let vertex_entry = |v: u32| serde_json::json!({ "mesh": SFM_MESH, "vertex": v });
    let surface_entry = |p: Vec3| -> Result<serde_json::Value, String> {
        let (sp, _) = closest_point_on_head(&head, &[0], p).ok_or("no triangles")?;
        Ok(triangle_entry(sp))
    };
    for (label, l) in FROM_IBUG {
        out.insert(label.into(), vertex_entry(vertex(l)?));
    }
    for (label, v) in JAW {
        out.insert(label.into(), vertex_entry(v));
    }
    // Inner mouth corners: iBUG 61 and 65 are not in the map. The SFM's mouth is a hole
    // whose rim is the inner lip contour; its outermost rim vertices are the inner corners.
    let rim = boundary_loop_through(&model.triangles, vertex(63)?)
        .ok_or("inner upper lip 63 is not on the mouth hole's rim")?;
    let by_x = |a: &&u32, b: &&u32| at(**a).x.total_cmp(&at(**b).x);
    let left = *rim.iter().max_by(by_x).ok_or("empty rim")?;
    let right = *rim.iter().min_by(by_x).ok_or("empty rim")?;
    out.insert("2.4".into(), vertex_entry(left));
    out.insert("2.5".into(), vertex_entry(right));
    for (label, [a, b]) in EYELIDS {
        out.insert(
            label.into(),
            surface_entry((at(vertex(a)?) + at(vertex(b)?)) * 0.5)?,
        );
    }
    // No eyeballs: the pupils sit at the centre of each eye's six landmarks, on the skin.
    for (label, first) in [("3.5", 43u32), ("3.6", 37)] {
        let mut c = Vec3::ZERO;
        for l in first..first + 6 {
            c += at(vertex(l)?);
        }
        out.insert(label.into(), surface_entry(c / 6.0)?);
    }
    // Label order as MPEG-4 numbers them (2.1, 2.2, ..., 2.10), not as strings sort.
    let mut keys: Vec<&String> = out.keys().collect();
    keys.sort_by_key(|k| {
        let (g, i) = k.split_once('.').unwrap_or(("0", "0"));
        (g.parse::<u32>().unwrap_or(0), i.parse::<u32>().unwrap_or(0))
    });
    let mut text = String::from("{\n \"feature_points\": {\n");
    for (n, k) in keys.iter().enumerate() {
        let sep = if n + 1 == keys.len() { "" } else { "," };
        text += &format!("  \"{k}\": {}{sep}\n", out[*k]);
    }
    text += " }\n}\n";
    let path = dir.join("sfm_shape_3448.fp.json");
    std::fs::write(&path, text)?;
    println!(
        "{}: {} points; inner mouth corners 2.4 = vertex {left}, 2.5 = vertex {right}",
        path.display(),
        out.len()
    );
    Ok(())
}

fn triangle_entry(sp: SurfacePoint) -> serde_json::Value {
    // 6 decimals: far below the SFM's 3.8 mm mean edge.
    let r = |x: f64| (x * 1e6).round() / 1e6;
    let (a, b) = (r(sp.barycentric[0] as f64), r(sp.barycentric[1] as f64));
    let w = [a, b, r(1.0 - a - b)];
    serde_json::json!({ "mesh": SFM_MESH, "triangle": sp.triangle, "barycentric": w })
}

/// `N = V` lines of the `[landmark_mappings]` table: 1-based iBUG landmark → SFM vertex.
fn read_ibug_map(text: &str) -> Result<HashMap<u32, u32>, String> {
    let mut map = HashMap::new();
    let mut in_table = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.starts_with('[') {
            in_table = line == "[landmark_mappings]";
            continue;
        }
        if !in_table || line.is_empty() {
            continue;
        }
        let (l, v) = line
            .split_once('=')
            .ok_or_else(|| format!("ibug_to_sfm.txt:{}: expected N = V", n + 1))?;
        let parse = |s: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|e| format!("ibug_to_sfm.txt:{}: {e}", n + 1))
        };
        map.insert(parse(l)?, parse(v)?);
    }
    Ok(map)
}

/// The vertices of the boundary loop (edges used by one triangle) through `start`.
fn boundary_loop_through(triangles: &[[u32; 3]], start: u32) -> Option<Vec<u32>> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    for (&(a, b), &c) in &count {
        if c == 1 {
            next.entry(a).or_default().push(b);
            next.entry(b).or_default().push(a);
        }
    }
    next.get(&start)?;
    let (mut seen, mut stack) = (vec![start], vec![start]);
    while let Some(v) = stack.pop() {
        for &w in next.get(&v).into_iter().flatten() {
            if !seen.contains(&w) {
                seen.push(w);
                stack.push(w);
            }
        }
    }
    Some(seen)
}
