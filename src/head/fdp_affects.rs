//! Which mesh an Xface FDP item's `affects` names, for any head file.
//!
//! Xface names a mesh by the loader's name (VRML DEF, OBJ `g`/`o`), and that is tried first.
//! Other MPEG-4 players name an OBJ head's mesh by the file's name, with its extension
//! (`affects="head.obj"`) or without; such a player loads the file as one mesh, so its vertex
//! indices count over the whole file. A head with a single mesh takes every item.

use super::Head;
use crate::xface::{Fdp, FdpItem};

/// `fdp` with every item's `affects` rewritten to a mesh name of `head` and, where it named the
/// file, its indices made local to the mesh that holds the pivot; items it cannot place keep
/// their `affects` (the readers skip them with a warning). Warnings say what was re-read.
pub fn resolve_fdp_meshes(fdp: &Fdp, head: &Head) -> (Fdp, Vec<String>) {
    let mut out = fdp.clone();
    let mut warnings = Vec::new();
    let file = head
        .source
        .rsplit(['/', '\\'])
        .next()
        .unwrap_or(&head.source);
    let stem = file.rsplit_once('.').map_or(file, |(s, _)| s);
    let names_file = |a: &str| a == file || a == stem || a.eq_ignore_ascii_case(file);
    // First vertex (file-global) of each mesh, in the file's order.
    let starts: Vec<usize> = head
        .meshes
        .iter()
        .scan(0usize, |next, m| {
            let s = *next;
            *next += m.positions.len();
            Some(s)
        })
        .collect();
    let named_after_file = head
        .meshes
        .iter()
        .find(|m| m.name == stem || m.name == file)
        .map(|m| m.name.clone());
    let (mut guessed, mut cut) = (0usize, 0usize);
    for item in &mut out.items {
        if head.mesh_index(&item.affects).is_some() {
            continue;
        }
        if names_file(&item.affects) {
            match (&named_after_file, head.meshes.len()) {
                (Some(name), _) => item.affects = name.clone(),
                (None, 1) => item.affects = head.meshes[0].name.clone(),
                (None, _) => cut += localise(item, head, &starts),
            }
        } else if head.meshes.len() == 1 {
            item.affects = head.meshes[0].name.clone();
            guessed += 1;
        }
    }
    if guessed > 0 {
        warnings.push(format!(
            "{}: {guessed} <fdp> items name neither the mesh {:?} nor the file {file}; read as on that mesh, the head's only one",
            fdp.source, head.meshes[0].name
        ));
    }
    if cut > 0 {
        warnings.push(format!(
            "{}: {cut} influence indices lie on another mesh than their item's pivot; they are not moved",
            fdp.source
        ));
    }
    (out, warnings)
}

/// Makes a file-global item local to the mesh holding its pivot; returns how many indices of
/// other meshes it dropped. An out-of-range pivot is left for the readers to report.
fn localise(item: &mut FdpItem, head: &Head, starts: &[usize]) -> usize {
    let pivot = item.index as usize;
    let Some(m) = (0..head.meshes.len())
        .find(|&m| pivot >= starts[m] && pivot < starts[m] + head.meshes[m].positions.len())
    else {
        return 0;
    };
    let (lo, hi) = (starts[m], starts[m] + head.meshes[m].positions.len());
    item.affects = head.meshes[m].name.clone();
    item.index = (pivot - lo) as u32;
    let before = item.indices.len();
    item.indices = item
        .indices
        .iter()
        .filter(|&&i| (lo..hi).contains(&(i as usize)))
        .map(|&i| i - lo as u32)
        .collect();
    before - item.indices.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;
    use glam::Vec3;

    fn head(names: &[&str]) -> Head {
        let tri = |n: &str| Mesh::new(n, vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        Head {
            source: "head.obj".into(),
            meshes: names.iter().map(|n| tri(n)).collect(),
        }
    }

    fn fdp(affects: &str, index: u32, indices: &str) -> Fdp {
        crate::xface::parse_fdp(
            &format!(
                r#"<xfdp><fdp name="2.1" index="{index}" affects="{affects}"><indices>{indices}</indices></fdp></xfdp>"#
            ),
            "h.fdp",
        )
        .unwrap()
    }

    #[test]
    fn a_mesh_name_wins_then_the_file_name_then_the_only_mesh() {
        let (same, w) = resolve_fdp_meshes(&fdp("skin", 1, "0 1"), &head(&["skin", "eye"]));
        assert_eq!((same.items[0].affects.as_str(), w.len()), ("skin", 0));
        for name in ["head.obj", "head"] {
            let (got, w) = resolve_fdp_meshes(&fdp(name, 1, "0 1"), &head(&["head", "eye"]));
            assert_eq!(got.items[0].affects, "head", "{name}");
            assert!(w.is_empty(), "the mesh is named after the file: {w:?}");
            let (got, w) = resolve_fdp_meshes(&fdp(name, 1, "0 1"), &head(&["mesh_1"]));
            assert_eq!(got.items[0].affects, "mesh_1", "{name}");
            assert!(
                w.is_empty(),
                "the file of a one-mesh head is that mesh: {w:?}"
            );
        }
        let (got, w) = resolve_fdp_meshes(&fdp("face.wrl", 2, "0 2"), &head(&["only"]));
        assert_eq!(
            (got.items[0].affects.as_str(), got.items[0].index),
            ("only", 2)
        );
        assert!(w[0].contains("the head's only one"), "{w:?}");
    }

    #[test]
    fn the_file_name_on_several_meshes_counts_over_the_whole_file() {
        // Vertices 0-2 are mesh "a", 3-5 mesh "b": pivot 4 is b's vertex 1.
        let (got, w) = resolve_fdp_meshes(&fdp("head.obj", 4, "1 3 5"), &head(&["a", "b"]));
        let item = &got.items[0];
        assert_eq!((item.affects.as_str(), item.index), ("b", 1));
        assert_eq!(item.indices, vec![0, 2]);
        assert!(
            w[0].contains("1 influence indices lie on another mesh"),
            "{w:?}"
        );
        let (lost, _) = resolve_fdp_meshes(&fdp("nose", 4, "1"), &head(&["a", "b"]));
        assert_eq!(
            lost.items[0].affects, "nose",
            "left for the readers to skip"
        );
    }
}
