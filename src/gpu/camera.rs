//! Framing the face: where the camera looks from, in the head frame (+y up, +z the face's front).

use crate::head::{FeaturePoints, Head};
use glam::{Mat4, Vec3};

/// A perspective camera orbiting a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Point looked at, head frame.
    pub target: Vec3,
    /// Radius of the region to keep in view.
    pub radius: f32,
    /// Turn about +y in degrees: positive shows the face's left side.
    pub yaw_deg: f32,
    /// Tilt in degrees: positive looks from above.
    pub pitch_deg: f32,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f32,
    /// Distance scale on top of the fitting distance (mouse zoom).
    pub zoom: f32,
}

/// Named views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Front,
    ThreeQuarter,
    Profile,
}

impl View {
    pub fn yaw_deg(self) -> f32 {
        match self {
            View::Front => 0.0,
            View::ThreeQuarter => 35.0,
            View::Profile => 90.0,
        }
    }
}

impl Camera {
    /// Frames the face: the feature points' bounds when there are enough, else the head's.
    pub fn framing(head: &Head, points: Option<&FeaturePoints>) -> Camera {
        let fp: Vec<Vec3> = points
            .map(|p| p.points.values().map(|sp| sp.position(head)).collect())
            .unwrap_or_default();
        let (lo, hi) = if fp.len() >= 4 {
            fp.iter()
                .fold((fp[0], fp[0]), |(l, h), &p| (l.min(p), h.max(p)))
        } else {
            head.bounds()
                .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)))
        };
        let centre = (lo + hi) * 0.5;
        // NOTE: feature points span brows to chin; 1.35 adds forehead, hairline and ears.
        let radius = if fp.len() >= 4 {
            0.5 * (hi - lo).length() * 1.35
        } else {
            0.5 * (hi - lo).length()
        };
        Camera {
            target: centre,
            radius: radius.max(1e-6),
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            fov_y_deg: 22.0,
            zoom: 1.0,
        }
    }

    /// Camera position, head frame.
    pub fn eye(&self) -> Vec3 {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        let dir = Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            yaw.cos() * pitch.cos(),
        );
        self.target + dir * self.distance()
    }

    fn distance(&self) -> f32 {
        self.zoom * self.radius / (0.5 * self.fov_y_deg.to_radians()).sin()
    }

    /// `clip_from_head` for an image of `aspect` = width / height (wgpu clip depth 0..1).
    pub fn clip_from_head(&self, aspect: f32) -> Mat4 {
        let d = self.distance();
        // Narrow images fit the radius horizontally too.
        let fov = if aspect < 1.0 {
            2.0 * ((0.5 * self.fov_y_deg.to_radians()).tan() / aspect).atan()
        } else {
            self.fov_y_deg.to_radians()
        };
        let clip_from_view = glam::camera::rh::proj::directx::perspective(
            fov,
            aspect,
            (d - 3.0 * self.radius).max(d * 0.01),
            d + 3.0 * self.radius,
        );
        let view_from_head = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y);
        clip_from_view * view_from_head
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_image_centre_from_any_view() {
        let mut c = Camera {
            target: Vec3::new(1.0, 2.0, 3.0),
            radius: 5.0,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            fov_y_deg: 22.0,
            zoom: 1.0,
        };
        for (yaw, pitch) in [(0.0, 0.0), (35.0, 10.0), (90.0, -20.0)] {
            c.yaw_deg = yaw;
            c.pitch_deg = pitch;
            let p = c.clip_from_head(1.0).project_point3(c.target);
            assert!(
                p.x.abs() < 1e-5 && p.y.abs() < 1e-5 && (0.0..1.0).contains(&p.z),
                "{p}"
            );
        }
        c.yaw_deg = 90.0;
        assert!(
            c.eye().x > c.target.x + 1.0,
            "positive yaw looks at the face's left side"
        );
    }
}
