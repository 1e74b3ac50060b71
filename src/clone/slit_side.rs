//! Which side of a slit of the face — the lips, an eyelid — a point lies on, in the face frame
//! (+x the face's left, +y up).

use crate::head::{FeaturePoints, Head};
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlitSide {
    Upper,
    Lower,
    Neither,
}

/// A polyline through a slit's two corners and the midpoint of its two centre points, and the
/// band around it that counts as its upper and lower side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slit {
    pub right: Vec3,
    pub middle: Vec3,
    pub left: Vec3,
    /// Half-height of the band (model units).
    pub band: f32,
}

impl Slit {
    /// Through `corners` (either order) and the midpoint of `centres`; `None` when the head
    /// lacks one of the points or the corners coincide in x.
    pub fn through(
        points: &FeaturePoints,
        head: &Head,
        corners: [&str; 2],
        centres: [&str; 2],
    ) -> Option<Slit> {
        let at = |l: &str| points.position(l, head);
        let (a, b) = (at(corners[0])?, at(corners[1])?);
        let (right, left) = if a.x < b.x { (a, b) } else { (b, a) };
        let middle = (at(centres[0])? + at(centres[1])?) * 0.5;
        // NOTE: 40 % of the slit's width reaches past the outer lip contour (8.1, 8.2), or the
        // lids, on typical faces without reaching the nose, the chin or the brows.
        let band = 0.4 * (left.x - right.x);
        (band > 0.0).then_some(Slit {
            right,
            middle,
            left,
            band,
        })
    }

    /// The line where the lips meet: inner corners 2.5 and 2.4, inner lip midpoints 2.2/2.3.
    pub fn lips(points: &FeaturePoints, head: &Head) -> Option<Slit> {
        Slit::through(points, head, ["2.5", "2.4"], ["2.2", "2.3"])
    }

    /// Height of `p` above the polyline.
    pub fn offset(&self, p: Vec3) -> f32 {
        let (a, b) = if p.x < self.middle.x {
            (self.right, self.middle)
        } else {
            (self.middle, self.left)
        };
        let t = ((p.x - a.x) / (b.x - a.x).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
        p.y - (a.y + (b.y - a.y) * t)
    }

    /// Upper or lower inside the band between the corners, else neither.
    pub fn side(&self, p: Vec3) -> SlitSide {
        if p.x <= self.right.x || p.x >= self.left.x {
            return SlitSide::Neither;
        }
        let dy = self.offset(p);
        if dy.abs() > self.band {
            SlitSide::Neither
        } else if dy >= 0.0 {
            SlitSide::Upper
        } else {
            SlitSide::Lower
        }
    }
}
