//! The 24 turns that map the coordinate axes onto signed axes: the orientations a head file's
//! frame can have by convention (y or z up, facing any axis).

use glam::{Mat3, Quat, Vec3};

/// Every axis-to-axis turn, each turning the head frame's (+z facing, +y up) onto one
/// perpendicular (facing, up) pair of signed axes; the identity first.
pub fn axis_turns() -> Vec<Mat3> {
    let axes = [Vec3::Z, Vec3::Y, Vec3::X, -Vec3::Z, -Vec3::Y, -Vec3::X];
    let mut out = vec![Mat3::IDENTITY];
    for facing in axes {
        for up in [Vec3::Y, Vec3::Z, Vec3::X, -Vec3::Y, -Vec3::Z, -Vec3::X] {
            // Right-handed: x = y × z.
            let turn = Mat3::from_cols(up.cross(facing), up, facing);
            if facing.dot(up) == 0.0 && !out.contains(&turn) {
                out.push(turn);
            }
        }
    }
    out
}

/// The axis-to-axis turn nearest the rotation `turn`, and the angle between them in degrees.
pub fn nearest_axis_turn(turn: Mat3) -> (Mat3, f32) {
    let q = Quat::from_mat3(&turn).normalize();
    axis_turns()
        .into_iter()
        .map(|r| {
            let angle = Quat::from_mat3(&r).angle_between(q).to_degrees();
            (r, angle)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Mat3::IDENTITY, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_24_distinct_proper_turns_the_identity_first() {
        let t = axis_turns();
        assert_eq!(t.len(), 24);
        assert_eq!(t[0], Mat3::IDENTITY);
        for (i, r) in t.iter().enumerate() {
            assert!((r.determinant() - 1.0).abs() < 1e-6);
            assert!(!t[..i].contains(r));
        }
    }

    #[test]
    fn the_nearest_turn_of_a_tilted_z_up_frame_is_z_up() {
        let z_up = Mat3::from_rotation_x(90f32.to_radians());
        let (r, angle) = nearest_axis_turn(z_up * Mat3::from_rotation_y(3f32.to_radians()));
        assert!((r - z_up).to_cols_array().iter().all(|x| x.abs() < 1e-6));
        assert!((angle - 3.0).abs() < 0.01, "{angle}");
    }
}
