//! The player: the only room with threads. Schedules, sinks, the offscreen and window loops.
mod clock;
mod frame_schedule;
mod play_window;
mod render_offscreen;
mod sink_png;
mod sink_video;

pub use clock::{Clock, RateMeter};
pub use frame_schedule::frame_schedule;
pub use play_window::{PlayError, PlayJob, PlayStats, play_window, play_window_stats};
pub use render_offscreen::{RenderError, RenderJob, render_offscreen};
pub use sink_png::{PngSink, existing_frames, frame_path, is_frame_name};
pub use sink_video::{VideoSink, ffmpeg_available};
