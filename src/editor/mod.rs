//! The feature-point editor (`faplay fp`, feature `editor`): points placed by clicks on the drawn head, re-cloned live.
mod edit_points;
mod editor_window;
mod pick_ray;

pub use edit_points::PointEditor;
pub use editor_window::{CloneSourceOwned, EditEvent, EditJob, EditOutcome, run_editor};
pub use pick_ray::{head_to_pixel, pixel_ray};
