//! Pixels to rays and back: the camera's projection inverted, for clicks on the drawn head.

use crate::gpu::Camera;
use glam::{Vec3, Vec4};

/// The ray through `pixel` (physical pixels from the top-left corner, as the window's cursor
/// gives them) of an image of `size`: its origin on the near plane and its direction, both in
/// the head frame.
pub fn pixel_ray(camera: &Camera, size: (u32, u32), pixel: (f32, f32)) -> (Vec3, Vec3) {
    let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
    let head_from_clip = camera.clip_from_head(w / h).inverse();
    // wgpu's clip space: x right, y up, depth 0 (near) to 1 (far).
    let (x, y) = (2.0 * pixel.0 / w - 1.0, 1.0 - 2.0 * pixel.1 / h);
    let at = |depth: f32| {
        let p = head_from_clip * Vec4::new(x, y, depth, 1.0);
        p.truncate() / p.w
    };
    let (near, far) = (at(0.0), at(1.0));
    (near, (far - near).normalize())
}

/// Where `p` (head frame) is drawn in an image of `size`, in physical pixels from the top-left
/// corner; `None` behind the camera.
pub fn head_to_pixel(camera: &Camera, size: (u32, u32), p: Vec3) -> Option<(f32, f32)> {
    let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
    let c = camera.clip_from_head(w / h) * p.extend(1.0);
    if c.w <= 0.0 {
        return None;
    }
    let ndc = c.truncate() / c.w;
    Some(((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixel_ray_passes_through_the_point_drawn_there() {
        let camera = Camera {
            target: Vec3::new(0.0, 1.0, 0.0),
            radius: 2.0,
            yaw_deg: 20.0,
            pitch_deg: -10.0,
            fov_y_deg: 22.0,
            zoom: 1.0,
        };
        let size = (640, 480);
        for p in [Vec3::new(0.3, 1.2, 0.5), Vec3::new(-1.0, 0.2, -0.4)] {
            let px = head_to_pixel(&camera, size, p).unwrap();
            let (o, d) = pixel_ray(&camera, size, px);
            let off = (p - o) - d * (p - o).dot(d);
            assert!(off.length() < 1e-4 * camera.radius, "{p}: {off}");
        }
        let (_, d) = pixel_ray(&camera, size, (320.0, 240.0));
        let look = (camera.target - camera.eye()).normalize();
        assert!(d.dot(look) > 0.9999, "the centre pixel looks at the target");
    }
}
