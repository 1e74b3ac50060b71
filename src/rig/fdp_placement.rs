//! An Xface FDP's header placement at load time: the model turned the way its author saw it.

use crate::fat::Fat;
use crate::head::Head;
use crate::xface::Fdp;

/// Turns every mesh of `head` by the FDP header's rotation, as Xface draws the model
/// ([`crate::xface::FdpPlacement`]), so the head frame is the face frame its author saw (+y
/// up, +z towards the viewer). The translation is left out: in Xface it is where the camera
/// looks, and faplay's camera frames the face from its points. Returns the rotation, `None`
/// when the header turns nothing (Song's angle is 0).
pub fn place_as_authored(head: &mut Head, fdp: &Fdp) -> Option<glam::Mat4> {
    let r = fdp.placement?.rotation()?;
    for mesh in &mut head.meshes {
        mesh.head_from_mesh = r * mesh.head_from_mesh;
    }
    Some(r)
}

/// Xface deforms the model in its own coordinates and turns the result for display, so a
/// table made from the FDP (in model coordinates) turns with the model.
pub fn turn_tables(fat: &mut Fat, r: glam::Mat4) {
    for d in &mut fat.meshes {
        for v in &mut d.displacements {
            *v = r.transform_vector3(*v);
        }
    }
}
