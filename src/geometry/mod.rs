//! Geometry helpers shared by the rig builder and the cloner.
mod fit_sphere;

pub use fit_sphere::fit_sphere;
