//! How the source's head frame sits in the target's, for carrying motion over per FAPU
//! (`Motion::Transported`): the similarity through the two heads' feature points (Umeyama
//! 1991, `geometry::fit_similarity`), its turn taken to an axis convention when near one.

use crate::geometry::{fit_similarity, nearest_axis_turn};
use glam::{Mat3, Quat, Vec3};

/// The turn from the source's head frame to the target's, and the scale of lengths (target
/// over source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HeadFrames {
    pub target_from_source: Mat3,
    pub scale: f32,
}

/// Fitted turns within this many degrees of an axis-to-axis turn are taken to be it.
// NOTE: between two people in one head frame the fit itself turns by 2–3° (the ICT
// identities), which turned their cloned motion by as much and doubled its error (1.2–2.7 %
// against 0.8–1.9 % snapped); a head modelled tilted, or in another axis convention (z up,
// facing −y), is turned by more.
const SNAP_FROM: f32 = 10.0;
/// From this many degrees on the fitted turn is kept as it is.
const SNAP_UNTIL: f32 = 20.0;

/// The similarity that best maps the source's feature points `s` onto the target's `t`: its
/// scale, and its turn taken to the nearest axis-to-axis turn within [`SNAP_FROM`] of one,
/// kept as fitted from [`SNAP_UNTIL`] on, and turned smoothly between the two in between (so
/// moving a point never makes the tables jump). The identity at scale 1 when none fits.
pub(super) fn fit_head_frames(s: &[Vec3], t: &[Vec3]) -> HeadFrames {
    let none = HeadFrames {
        target_from_source: Mat3::IDENTITY,
        scale: 1.0,
    };
    let Some(m) = fit_similarity(s, t) else {
        return none;
    };
    let m = Mat3::from_mat4(m);
    let scale = m.x_axis.length();
    let fitted = m * (1.0 / scale.max(f32::MIN_POSITIVE));
    if !fitted.is_finite() || !scale.is_finite() || scale <= 0.0 {
        return none;
    }
    let (snapped, angle) = nearest_axis_turn(fitted);
    let w = ((angle - SNAP_FROM) / (SNAP_UNTIL - SNAP_FROM)).clamp(0.0, 1.0);
    let w = w * w * (3.0 - 2.0 * w);
    let (a, b) = (Quat::from_mat3(&snapped), Quat::from_mat3(&fitted));
    HeadFrames {
        target_from_source: Mat3::from_quat(a.slerp(b, w).normalize()),
        scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<Vec3> {
        (0..12)
            .map(|i| {
                let t = i as f32;
                Vec3::new((1.3 * t).sin(), (0.7 * t).cos() * 1.5, 0.2 * t - 1.0)
            })
            .collect()
    }

    fn turned(r: Mat3, scale: f32) -> Vec<Vec3> {
        points()
            .iter()
            .map(|&p| scale * (r * p) + Vec3::new(3.0, -1.0, 0.5))
            .collect()
    }

    fn close(a: Mat3, b: Mat3) -> bool {
        (a - b).to_cols_array().iter().all(|x| x.abs() < 1e-4)
    }

    #[test]
    fn the_turn_between_two_heads_snaps_to_axis_conventions_and_keeps_a_real_tilt() {
        let s = points();
        let turn = |r: Mat3, scale: f32| fit_head_frames(&s, &turned(r, scale));
        // Same frame, another scale: no turn, and the scale.
        let same = turn(Mat3::IDENTITY, 2.0);
        assert!(close(same.target_from_source, Mat3::IDENTITY));
        assert!((same.scale - 2.0).abs() < 1e-4);
        // A few degrees, as between two people: taken as no turn.
        let few = Mat3::from_rotation_x(4f32.to_radians());
        assert!(close(turn(few, 1.0).target_from_source, Mat3::IDENTITY));
        // Z up against y up: exactly the quarter turn, however the points scatter about it.
        let z_up = Mat3::from_rotation_x(90f32.to_radians());
        let near_z_up = z_up * Mat3::from_rotation_y(3f32.to_radians());
        assert!(close(turn(near_z_up, 0.5).target_from_source, z_up));
        // A head modelled tilted by 25°: its tilt.
        let tilt = Mat3::from_rotation_y(25f32.to_radians());
        assert!(close(turn(tilt, 1.0).target_from_source, tilt));
        // Between the two, the turn grows with the tilt without a jump.
        let angle_of = |deg: f32| {
            let r = turn(Mat3::from_rotation_y(deg.to_radians()), 1.0).target_from_source;
            Quat::from_mat3(&r)
                .angle_between(Quat::IDENTITY)
                .to_degrees()
        };
        let mut last = 0.0;
        for tenth in 40..=250 {
            let a = angle_of(tenth as f32 / 10.0);
            assert!(
                a >= last - 1e-3 && a - last < 0.6,
                "{} degrees: {a} after {last}",
                tenth as f32 / 10.0
            );
            last = a;
        }
        // No fit (too few points): no turn, scale 1.
        let none = fit_head_frames(&s[..2], &s[..2]);
        assert_eq!((none.target_from_source, none.scale), (Mat3::IDENTITY, 1.0));
    }
}
