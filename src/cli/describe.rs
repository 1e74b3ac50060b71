//! What a stream or a head holds, as `faplay info` prints it.

use super::error::CliError;
use faplay::fap::FapStream;
use faplay::head::Head;
use faplay::mpeg4::{self, FapuKind, NUM_FAPS};
use faplay::rig::{FatOrigin, Rig};
use std::fmt::Write;
use std::path::Path;

pub fn describe_stream(path: &Path, s: &FapStream) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "{}: MPEG-4 FAP stream", path.display());
    match &s.header {
        Some(h) => {
            let _ = writeln!(o, "  version     {}", h.version);
            let _ = writeln!(o, "  name        {}", h.name);
            let _ = writeln!(o, "  fps         {}", h.fps);
            let _ = writeln!(
                o,
                "  frames      {} (header says {})",
                s.frames.len(),
                h.frame_count
            );
            let d = if s.frames.is_empty() {
                0.0
            } else {
                (s.frames.len() - 1) as f64 / h.fps as f64
            };
            let _ = writeln!(o, "  duration    {d:.3} s");
        }
        None => {
            let _ = writeln!(o, "  no header; frames {}", s.frames.len());
        }
    }
    if let (Some(a), Some(b)) = (s.frames.first(), s.frames.last()) {
        let _ = writeln!(o, "  numbers     {} .. {}", a.number, b.number);
    }
    let mut range = [(f32::INFINITY, f32::NEG_INFINITY, 0usize); NUM_FAPS];
    for f in &s.frames {
        for fap in f.mask.iter() {
            let r = &mut range[fap as usize - 1];
            let v = f.values[fap as usize - 1];
            *r = (r.0.min(v), r.1.max(v), r.2 + 1);
        }
    }
    let used: Vec<usize> = (0..NUM_FAPS).filter(|&i| range[i].2 > 0).collect();
    let _ = writeln!(o, "  FAPs used   {}", used.len());
    for i in used {
        let info = &mpeg4::FAPS[i];
        let (lo, hi, n) = range[i];
        if i < 2 {
            let _ = writeln!(
                o,
                "    {:>2} {:<22} in {n} frames (high-level: played as low-level FAPs, added)",
                i + 1,
                info.name
            );
        } else {
            let unit = info.fapu.map_or("", FapuKind::name);
            let _ = writeln!(
                o,
                "    {:>2} {:<22} {:>10.2} .. {:<10.2} {unit:<5} in {n} frames",
                i + 1,
                info.name,
                lo,
                hi
            );
        }
    }
    for w in &s.warnings {
        let _ = writeln!(o, "  warning: {w}");
    }
    o
}

/// What the loaders keep as it is but a reader may want to know (README "Hostile files").
fn oddities(m: &faplay::head::Mesh) -> String {
    let s = faplay::head::MeshStats::of(m);
    let parts: Vec<String> = [
        (s.pieces > 1, s.pieces, "pieces"),
        (
            s.non_manifold_edges > 0,
            s.non_manifold_edges,
            "non-manifold edges",
        ),
        (
            s.duplicate_vertices > 0,
            s.duplicate_vertices,
            "duplicate vertices",
        ),
        (s.zero_area > 0, s.zero_area, "zero-area triangles"),
        (s.unused_vertices > 0, s.unused_vertices, "unused vertices"),
    ]
    .into_iter()
    .filter(|(show, _, _)| *show)
    .map(|(_, n, what)| format!("{n} {what}"))
    .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join(", "))
    }
}

pub fn describe_head(
    path: Option<&Path>,
    rig: &Result<Rig, CliError>,
    bare: Option<&Head>,
) -> String {
    let mut o = String::new();
    let head = match (rig, bare) {
        (Ok(r), _) => &r.head,
        (Err(_), Some(h)) => h,
        (Err(e), None) => return format!("{e}\n"),
    };
    let name = path.map_or_else(
        || faplay::rig::SONG_NAME.to_string(),
        |p| p.display().to_string(),
    );
    let _ = writeln!(
        o,
        "{name}: head, {} meshes, {} vertices, {} triangles",
        head.meshes.len(),
        head.vertex_count(),
        head.triangle_count()
    );
    if let Some((lo, hi)) = head.bounds() {
        let _ = writeln!(
            o,
            "  bounds      {lo:.3} .. {hi:.3} (diagonal {:.3})",
            lo.distance(hi)
        );
    }
    for m in &head.meshes {
        let tex = m
            .materials
            .iter()
            .find_map(|mat| mat.texture.as_ref())
            .map_or(String::new(), |t| {
                format!(
                    ", texture {} {}x{}",
                    t.source,
                    t.image.width(),
                    t.image.height()
                )
            });
        let _ = writeln!(
            o,
            "  mesh {:<28} {:>6} v {:>6} t{}{}",
            m.name,
            m.positions.len(),
            m.triangles.len(),
            tex,
            oddities(m)
        );
    }
    let rig = match rig {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(o, "  not animatable: {e}");
            return o;
        }
    };
    let fps = &rig.feature_points;
    let labels: Vec<String> = fps.points.keys().map(|l| l.to_string()).collect();
    let _ = writeln!(
        o,
        "  feature points {} of 84 from {} (skin: {}): {}",
        labels.len(),
        fps.source,
        head.meshes[rig.skin].name,
        labels.join(" ")
    );
    o.push_str(&super::describe_points::describe_snapping(rig));
    if !fps.anchors.is_empty() {
        let a: Vec<String> = fps
            .anchors
            .iter()
            .map(|(l, sp)| format!("{l}@{}", head.meshes[sp.mesh].name))
            .collect();
        let _ = writeln!(o, "  anchors     {}", a.join(" "));
    }
    let _ = writeln!(o, "  FAPU used   {}", rig.fat.fapu);
    if let Some(d) = fps.declared_fapu {
        let _ = writeln!(o, "  declared    {d}");
    }
    // Each unit its points allow, so a head missing one point still shows the others
    // (Song lacks 9.15: its ES0 from 3.5/3.6 is 32.72 against the declared 35.31).
    let units: Vec<String> = FapuKind::DISTANCES
        .iter()
        .map(|k| {
            let (a, b, axis) = k.defining_points().expect("distance unit");
            match (fps.position(a, head), fps.position(b, head)) {
                (Some(pa), Some(pb)) => format!("{}0 {:.4}", k.name(), pa[axis] - pb[axis]),
                _ => format!("{}0 n/a (needs {a}, {b})", k.name()),
            }
        })
        .collect();
    let _ = writeln!(o, "  computed    {}", units.join("  "));
    let origin = match &rig.fat_origin {
        FatOrigin::Fdp(f) => format!("Xface FDP {f} + faplay rigid parts"),
        FatOrigin::Json(f) => format!("FAT JSON {f}"),
        FatOrigin::Cloned(f) => format!("cloned at load time from {f}"),
        FatOrigin::Morphs(f) => format!("FAP-named morph targets in {f}"),
        FatOrigin::Shapes(f) => f.clone(),
        FatOrigin::Neutral => "nowhere: no feature points, shown neutral".into(),
    };
    let (faps, own): (Vec<u8>, Vec<u8>) = rig
        .fat
        .faps()
        .into_iter()
        .partition(|&n| matches!(mpeg4::Channel::of(n), Some(mpeg4::Channel::Fap(_))));
    let _ = writeln!(
        o,
        "  FATs        {} FAPs, {} vertex entries, {} transforms, from {origin}",
        faps.len(),
        rig.fat.entry_count(),
        rig.fat.transforms.len()
    );
    let list: Vec<String> = faps
        .iter()
        .map(|f| format!("{f} {}", mpeg4::FAPS[*f as usize - 1].name))
        .collect();
    for chunk in list.chunks(4) {
        let _ = writeln!(o, "    {}", chunk.join(", "));
    }
    let high_level = rig.high_level();
    let own_names: Vec<String> = own
        .iter()
        .filter_map(|&n| mpeg4::Channel::of(n))
        .map(|c| c.name())
        .collect();
    let rest = match high_level.has_head_definitions() {
        true => "the others",
        false => "visemes and expressions",
    };
    if !own_names.is_empty() {
        let _ = writeln!(
            o,
            "  FAP 1, 2    the head's own tables (morph targets): {}",
            own_names.join(", ")
        );
    }
    let _ = writeln!(
        o,
        "  FAP 1, 2    {rest} as low-level FAPs: {}",
        high_level.source
    );
    let slits = faplay::clone::SlitSides::of(&rig.feature_points, head, rig.skin);
    let tears = faplay::fat::fap_tears(head, &rig.fat, rig.skin, &|a, b| slits.apart(a, b));
    if !tears.is_empty() {
        let _ = writeln!(
            o,
            "  tears       on {}, each FAP alone at the value moving a vertex {:.0} % of the diagonal (as bench clone); strain leaves out the {} edges across a lid or lip line:",
            head.meshes[rig.skin].name,
            100.0 * faplay::fat::TEAR_FRACTION,
            tears[0].metrics.left_out
        );
        let _ = writeln!(
            o,
            "    FAP  name                     value  flipped  strain p99  p99.9    max"
        );
        for t in &tears {
            let m = &t.metrics;
            let _ = writeln!(
                o,
                "    {:>3}  {:<24} {:>6.0}  {:>7}  {:>10.2}  {:>5.2}  {:>5.2}",
                t.fap,
                mpeg4::FAPS[t.fap as usize - 1].name,
                t.value,
                m.flipped,
                m.strain_p99,
                m.strain_p999,
                m.strain_max
            );
        }
    }
    if let Some(p) = &rig.parts {
        for (m, c, r) in &p.eyes {
            let _ = writeln!(
                o,
                "  eyeball     {} centre {c:.3} radius {r:.3}",
                head.meshes[*m].name
            );
        }
        if let Some(t) = p.lower_teeth {
            let _ = writeln!(
                o,
                "  jaw         {} follows FAPs 3, 14, 15 rigidly",
                head.meshes[t].name
            );
        }
        let _ = writeln!(
            o,
            "  head pivot  {:.3} (FAPs 48-50, 1e-5 rad per unit, M = Rx(48)·Ry(49)·Rz(50))",
            p.head_pivot
        );
    }
    o
}
