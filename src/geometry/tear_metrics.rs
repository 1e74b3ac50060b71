//! How torn a displacement field leaves a mesh: flipped triangles and edge strain.
//!
//! For a field `d` on a mesh at rest `x`, the strain of edge (i, j) is
//! `|d_i − d_j| / |x_i − x_j|`: 0 for a rigid translation, about the field's gradient where it
//! is smooth, and large where neighbouring vertices jump apart (a tear, a "drawer" edge). A
//! triangle is flipped when its normal turns by more than 90° between rest and posed. Used by
//! `faplay info` and `faplay bench clone` to judge tables without a ground truth.

use glam::Vec3;

/// Tear figures of one displacement field on one mesh.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TearMetrics {
    /// Triangles whose normal turns by more than 90° (degenerate ones are not counted).
    pub flipped: usize,
    /// Edge strain percentiles over the mesh's edges (every one, or those
    /// [`tear_metrics_except`] keeps; nearest rank).
    pub strain_p99: f32,
    pub strain_p999: f32,
    pub strain_max: f32,
    /// Edges measured (zero-length ones are left out).
    pub edges: usize,
    /// Edges the caller left out of the strain ([`tear_metrics_except`]: across a slit).
    pub left_out: usize,
    /// Largest displacement of any vertex.
    pub largest: f32,
}

/// Every triangle's edges, one entry per triangle that has it, as (low, high) vertex pairs,
/// sorted (degenerate edges left out).
fn triangle_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges
}

/// Every undirected edge of `triangles` once, as (low, high) vertex pairs, sorted.
pub fn mesh_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut edges = triangle_edges(triangles);
    edges.dedup();
    edges
}

/// The edges of `triangles` on one triangle only, the mesh's borders (holes and open rims), as
/// (low, high) vertex pairs, sorted.
pub fn border_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    triangle_edges(triangles)
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() == 1)
        .map(|run| run[0])
        .collect()
}

/// Strain of every edge of `edges` (see the module), `None` for a zero-length edge.
pub fn edge_strains(
    rest: &[Vec3],
    edges: &[(u32, u32)],
    displacement: &[Vec3],
) -> Vec<Option<f32>> {
    edges
        .iter()
        .map(|&(a, b)| {
            let (a, b) = (a as usize, b as usize);
            let length = rest[a].distance(rest[b]);
            (length > 0.0).then(|| (displacement[a] - displacement[b]).length() / length)
        })
        .collect()
}

/// Per vertex, the largest strain of its edges (0 for a vertex on no edge).
pub fn vertex_strain(
    vertex_count: usize,
    edges: &[(u32, u32)],
    strains: &[Option<f32>],
) -> Vec<f32> {
    let mut out = vec![0.0f32; vertex_count];
    for (&(a, b), s) in edges.iter().zip(strains) {
        if let Some(s) = *s {
            out[a as usize] = out[a as usize].max(s);
            out[b as usize] = out[b as usize].max(s);
        }
    }
    out
}

/// Whether a triangle's normal turns by more than 90° from corners `before` to `after`
/// (a degenerate `before` never does).
pub fn turns_over(before: [Vec3; 3], after: [Vec3; 3]) -> bool {
    let normal = |[a, b, c]: [Vec3; 3]| (b - a).cross(c - a);
    let (n0, n1) = (normal(before), normal(after));
    n0.length_squared() > 0.0 && n0.dot(n1) < 0.0
}

/// Triangles whose normal turns by more than 90° when `displacement` is added to `rest`.
pub fn flipped_triangles(rest: &[Vec3], triangles: &[[u32; 3]], displacement: &[Vec3]) -> usize {
    triangles
        .iter()
        .filter(|t| {
            turns_over(
                t.map(|i| rest[i as usize]),
                t.map(|i| rest[i as usize] + displacement[i as usize]),
            )
        })
        .count()
}

/// The value at quantile `q` (0..=1) of `sorted` by nearest rank; 0 when empty.
pub fn nearest_rank(sorted: &[f32], q: f64) -> f32 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Flipped triangles and strain percentiles of `displacement` (#V, same frame as `rest`).
pub fn tear_metrics(rest: &[Vec3], triangles: &[[u32; 3]], displacement: &[Vec3]) -> TearMetrics {
    tear_metrics_except(rest, triangles, displacement, &|_, _| false)
}

/// [`tear_metrics`] with the edges (a, b) that `skip` names left out of the strain, as
/// edges across a slit whose two sides move apart by design (a closed mesh's lid or lip line);
/// flipped triangles still count everywhere.
pub fn tear_metrics_except(
    rest: &[Vec3],
    triangles: &[[u32; 3]],
    displacement: &[Vec3],
    skip: &dyn Fn(u32, u32) -> bool,
) -> TearMetrics {
    let all = mesh_edges(triangles);
    let edges: Vec<(u32, u32)> = all.iter().copied().filter(|&(a, b)| !skip(a, b)).collect();
    let mut strains: Vec<f32> = edge_strains(rest, &edges, displacement)
        .into_iter()
        .flatten()
        .collect();
    strains.sort_by(f32::total_cmp);
    TearMetrics {
        left_out: all.len() - edges.len(),
        flipped: flipped_triangles(rest, triangles, displacement),
        strain_p99: nearest_rank(&strains, 0.99),
        strain_p999: nearest_rank(&strains, 0.999),
        strain_max: strains.last().copied().unwrap_or(0.0),
        edges: strains.len(),
        largest: displacement.iter().map(|d| d.length()).fold(0.0, f32::max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit grid of n × n squares in the xy plane, two triangles each (counter-clockwise).
    fn grid(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..=n)
            .flat_map(|y| (0..=n).map(move |x| Vec3::new(x as f32, y as f32, 0.0)))
            .collect();
        let id = |x: u32, y: u32| y * (n + 1) + x;
        let t = (0..n)
            .flat_map(|y| {
                (0..n).flat_map(move |x| {
                    [
                        [id(x, y), id(x + 1, y), id(x + 1, y + 1)],
                        [id(x, y), id(x + 1, y + 1), id(x, y + 1)],
                    ]
                })
            })
            .collect();
        (p, t)
    }

    #[test]
    fn a_grids_border_is_its_outline() {
        // 3 × 3 squares: 12 outline edges, the 21 inner ones shared by two triangles.
        let (_, t) = grid(3);
        let border = border_edges(&t);
        assert_eq!(border.len(), 12);
        assert_eq!(mesh_edges(&t).len(), 33);
        let on_outline = |v: u32| v % 4 == 0 || v % 4 == 3 || v < 4 || v >= 12;
        assert!(border.iter().all(|&(a, b)| on_outline(a) && on_outline(b)));
        assert!(border.windows(2).all(|w| w[0] < w[1]), "sorted, once each");
    }

    #[test]
    fn a_translation_has_no_strain_and_flips_nothing() {
        let (p, t) = grid(4);
        let d = vec![Vec3::new(3.0, -2.0, 1.0); p.len()];
        let m = tear_metrics(&p, &t, &d);
        assert_eq!((m.flipped, m.strain_max), (0, 0.0));
        assert_eq!(
            m.edges,
            4 * 5 * 2 + 16,
            "grid edges + one diagonal per square"
        );
        assert!((m.largest - 14f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn a_linear_field_has_its_gradient_as_strain() {
        // d = (0, 0, 0.5 x): axis edges along x strain 0.5, along y 0; diagonals 0.5/√2.
        let (p, t) = grid(4);
        let d: Vec<Vec3> = p.iter().map(|q| Vec3::new(0.0, 0.0, 0.5 * q.x)).collect();
        let m = tear_metrics(&p, &t, &d);
        assert!((m.strain_max - 0.5).abs() < 1e-6, "{m:?}");
        assert_eq!(m.flipped, 0);
        let s = edge_strains(&p, &mesh_edges(&t), &d);
        let diagonal = s
            .iter()
            .flatten()
            .filter(|x| (**x - 0.5 / 2f32.sqrt()).abs() < 1e-6);
        assert_eq!(diagonal.count(), 16);
    }

    #[test]
    fn a_jumping_vertex_shows_its_jump_and_flips_its_triangles() {
        // The centre vertex (2, 2) moves by 3 along +x; every other vertex stays.
        let (p, t) = grid(4);
        let mut d = vec![Vec3::ZERO; p.len()];
        let centre = 2 * 5 + 2;
        d[centre] = Vec3::new(3.0, 0.0, 0.0);
        let m = tear_metrics(&p, &t, &d);
        assert!(
            (m.strain_max - 3.0).abs() < 1e-6,
            "unit edge, jump 3: {m:?}"
        );
        // It passes its right neighbour (3, 2): the triangles on its right turn over, those
        // on its left only stretch.
        assert!(m.flipped >= 2, "{m:?}");
        let strains = edge_strains(&p, &mesh_edges(&t), &d);
        let v = vertex_strain(p.len(), &mesh_edges(&t), &strains);
        assert!((v[centre] - 3.0).abs() < 1e-6);
        assert_eq!(v[0], 0.0, "a corner far from the jump");
    }

    #[test]
    fn edges_left_out_carry_no_strain_and_their_triangles_still_flip() {
        // The centre vertex jumps by 3 along +x: left out, its edges show nothing, while the
        // triangles it turns over still count.
        let (p, t) = grid(4);
        let mut d = vec![Vec3::ZERO; p.len()];
        let centre = 2 * 5 + 2u32;
        d[centre as usize] = Vec3::new(3.0, 0.0, 0.0);
        let all = tear_metrics(&p, &t, &d);
        let m = tear_metrics_except(&p, &t, &d, &|a, b| a == centre || b == centre);
        assert_eq!(m.strain_max, 0.0, "{m:?}");
        assert_eq!(m.left_out, 6, "a grid vertex has six edges");
        assert_eq!(m.edges + m.left_out, all.edges);
        assert_eq!(m.flipped, all.flipped);
        assert!(all.flipped >= 2);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let s: Vec<f32> = (1..=1000).map(|k| k as f32).collect();
        assert_eq!(nearest_rank(&s, 0.99), 990.0);
        assert_eq!(nearest_rank(&s, 0.999), 999.0);
        assert_eq!(nearest_rank(&s, 1.0), 1000.0);
        assert_eq!(nearest_rank(&[], 0.5), 0.0);
    }
}
