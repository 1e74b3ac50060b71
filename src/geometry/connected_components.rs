//! Connected pieces of a triangle mesh.

/// Connected piece of each vertex (#V labels in 0..#V), joined through triangles; each
/// piece is labelled by its smallest vertex.
pub fn connected_components(vertices: usize, triangles: &[[u32; 3]]) -> Vec<u32> {
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    }
    let mut parent: Vec<u32> = (0..vertices as u32).collect();
    for t in triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    (0..vertices as u32).map(|v| find(&mut parent, v)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_apart_and_a_lone_vertex_are_three_pieces() {
        let triangles = [[0, 1, 2], [5, 4, 3], [2, 1, 0]];
        assert_eq!(
            connected_components(7, &triangles),
            vec![0, 0, 0, 3, 3, 3, 6]
        );
    }

    #[test]
    fn a_shared_vertex_joins_pieces() {
        let triangles = [[3, 4, 5], [0, 1, 2], [2, 3, 6]];
        assert_eq!(connected_components(7, &triangles), vec![0; 7]);
    }
}
