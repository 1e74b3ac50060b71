//! Whether a triangle mesh is a closed surface wound outward: then its back faces are always
//! hidden behind its front faces, and a renderer may cull them.

use glam::Vec3;
use std::collections::HashMap;

/// True when every directed edge of `triangles` (#T, indices into `positions`, #V by 3) is
/// met exactly once in the opposite direction (closed, consistently oriented, no edge shared
/// by more than two triangles) and the enclosed signed volume is positive: counter-clockwise
/// triangles seen from outside.
pub fn is_closed_outward(positions: &[Vec3], triangles: &[[u32; 3]]) -> bool {
    if triangles.is_empty() {
        return false;
    }
    // Directed edge → times seen; a closed oriented surface has each once, with its twin.
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * triangles.len());
    for t in triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let paired = edges
        .iter()
        .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1));
    if !paired {
        return false;
    }
    // Divergence theorem: 6 V = Σ a · (b × c).
    let six_volume: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
            a.dot(b.cross(c))
        })
        .sum();
    six_volume > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        // Counter-clockwise seen from outside.
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        (p, t)
    }

    #[test]
    fn a_tetrahedron_is_closed_outward_and_inside_out_or_open_it_is_not() {
        let (p, t) = tetrahedron();
        assert!(is_closed_outward(&p, &t));
        let flipped: Vec<[u32; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        assert!(!is_closed_outward(&p, &flipped), "wound inward");
        assert!(!is_closed_outward(&p, &t[..3]), "one face missing");
        let mut mixed = t.clone();
        mixed[0] = [0, 1, 2];
        assert!(
            !is_closed_outward(&p, &mixed),
            "one face wound the other way"
        );
        let mut doubled = t.clone();
        doubled.push(t[3]);
        assert!(!is_closed_outward(&p, &doubled), "an edge in three faces");
    }
}
