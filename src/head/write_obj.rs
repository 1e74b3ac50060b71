//! Writes posed meshes as Wavefront OBJ: one `o` per mesh, vertices in input order, in each
//! file's own (mesh-local) coordinates, so the result compares vertex by vertex with the input.

use super::Head;
use glam::Vec3;
use std::io::{self, Write};

/// Writes `head`'s meshes with positions `posed` (#meshes lists of #V positions, head frame).
pub fn write_obj(w: &mut impl Write, head: &Head, posed: &[Vec<Vec3>]) -> io::Result<()> {
    writeln!(w, "# faplay pose of {}", head.source)?;
    let (mut v_base, mut vt_base) = (1usize, 1usize);
    for (mesh, positions) in head.meshes.iter().zip(posed) {
        writeln!(w, "o {}", mesh.name)?;
        let mesh_from_head = mesh.head_from_mesh.inverse();
        let identity = mesh.head_from_mesh == glam::Mat4::IDENTITY;
        for &p in positions {
            // Identity placements skip the inverse so unposed vertices are written bit-exactly.
            let q = if identity {
                p
            } else {
                mesh_from_head.transform_point3(p)
            };
            writeln!(w, "v {} {} {}", q.x, q.y, q.z)?;
        }
        for uv in &mesh.uvs {
            writeln!(w, "vt {} {}", uv.x, uv.y)?;
        }
        let with_uv = mesh.triangle_uvs.len() == mesh.triangles.len() && !mesh.uvs.is_empty();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if with_uv {
                let u = mesh.triangle_uvs[t];
                writeln!(
                    w,
                    "f {}/{} {}/{} {}/{}",
                    tri[0] as usize + v_base,
                    u[0] as usize + vt_base,
                    tri[1] as usize + v_base,
                    u[1] as usize + vt_base,
                    tri[2] as usize + v_base,
                    u[2] as usize + vt_base
                )?;
            } else {
                writeln!(
                    w,
                    "f {} {} {}",
                    tri[0] as usize + v_base,
                    tri[1] as usize + v_base,
                    tri[2] as usize + v_base
                )?;
            }
        }
        v_base += positions.len();
        vt_base += mesh.uvs.len();
    }
    Ok(())
}
