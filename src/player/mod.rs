//! The player: the only room with threads. Schedules, sinks, the offscreen and window loops.
mod clock;
mod face_state;
mod frame_schedule;
mod play_window;
mod render_listen;
mod render_offscreen;
mod send_stream;
mod sink_png;
mod sink_video;
mod source_socket;

pub use clock::{Clock, RateMeter};
pub use face_state::FaceState;
pub use frame_schedule::frame_schedule;
pub use play_window::{LiveInput, PlayError, PlayJob, PlayStats, play_window, play_window_stats};
pub use render_listen::{ListenJob, ListenReport, interrupt_flag, render_listen};
pub use render_offscreen::{RenderError, RenderJob, render_offscreen};
pub use send_stream::{SendReport, send_stream};
pub use sink_png::{PngSink, existing_frames, frame_path, is_frame_name};
pub use sink_video::{VideoSink, ffmpeg_available};
pub use source_socket::{
    DEFAULT_IDLE_TIMEOUT, Event, MAX_REPLY, ServerOptions, ServerStats, SocketError, SocketServer,
    parse_listen_addr,
};
