//! The player: frame sources on a schedule into sinks, in one loop (see `run_player.rs`).
mod auth_token;
mod clock;
mod face_state;
mod frame_schedule;
mod frame_sink;
mod frame_source;
#[cfg(feature = "audio")]
mod play_sound;
mod read_wav;
#[cfg(feature = "gpu")]
mod render_batch;
#[cfg(feature = "gpu")]
mod render_offscreen;
mod run_player;
mod send_stream;
mod sink_png;
mod sink_video;
#[cfg(feature = "window")]
mod sink_window;
mod sound_playhead;
mod source_socket;

pub use auth_token::{
    AuthError, AuthForm, AuthToken, MAX_TOKEN_LEN, MIN_TOKEN_LEN, TOKEN_ENV, check_listen,
    parse_auth_line,
};
pub use clock::{Clock, RateMeter};
pub use face_state::FaceState;
pub use frame_schedule::{Schedule, follow_sound, frame_schedule};
pub use frame_sink::{FrameSink, SinkError};
pub use frame_source::{FrameSource, LiveSource, LiveStats, Received};
#[cfg(feature = "audio")]
pub use play_sound::{SoundError, SoundOut};
pub use read_wav::{WavError, WavInfo, read_wav_info, read_wav_samples, wav_info_from_bytes};
#[cfg(feature = "gpu")]
pub use render_batch::{BatchJob, BatchReport, render_batch};
#[cfg(feature = "gpu")]
pub use render_offscreen::{InFlight, OffscreenRenderer, RenderSettings, Sound, render_video};
pub use run_player::{
    Due, FrameRenderer, Next, Player, PlayerError, PlayerReport, StopReason, run_player,
    run_player_with,
};
pub use send_stream::{SendReport, send_stream};
pub use sink_png::{PngSink, encode_png, existing_frames, frame_path, is_frame_name};
pub use sink_video::{AudioTrack, VideoSink, ffmpeg_available};
#[cfg(feature = "editor")]
pub(crate) use sink_window::{
    ORBIT_DEG_PER_PX, PITCH_LIMIT_DEG, WindowSurface, ZOOM_RANGE, ZOOM_STEP, build_event_loop,
    open_window_surface,
};
#[cfg(feature = "window")]
pub use sink_window::{
    PlayError, PlayJob, PlayStats, attachments, play_window, play_window_stats, require_display,
};
pub use sound_playhead::{SoundClip, SoundClock, SoundPlayhead};
pub use source_socket::{
    DEFAULT_IDLE_TIMEOUT, Event, MAX_REPLY, ServerOptions, ServerStats, SocketError, SocketServer,
    parse_listen_addr,
};
