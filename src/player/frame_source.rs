//! What the player shows: the neutral face, a file's timeline, or the merged face state of
//! live input. Every source answers "the FAP values at stream time t" (in each FAP's FAPU);
//! a live source ignores t and answers its newest state.

use super::face_state::FaceState;
use super::source_socket::{Event, SocketServer};
use crate::fap::{HighLevel, MaskedPolicy, Timeline, mirror_lips};
use crate::fat::FapValues;
use crate::mpeg4::NUM_CHANNELS;
use std::time::{Duration, Instant};

pub enum FrameSource {
    /// Every FAP at 0.
    Neutral,
    /// A `.fap` file, interpolated between its frames.
    File(Timeline),
    /// Frames from the socket server, folded into one face.
    Live(LiveSource),
}

impl FrameSource {
    /// The values to show at stream time `t` (seconds).
    pub fn values(&self, t: f64) -> FapValues {
        match self {
            FrameSource::Neutral => [0.0; NUM_CHANNELS],
            FrameSource::File(timeline) => timeline.sample(t),
            FrameSource::Live(live) => live.values(),
        }
    }

    /// Length of one loop of the source in seconds (0: a still face or live input).
    pub fn duration(&self) -> f64 {
        match self {
            FrameSource::File(timeline) => timeline.duration(),
            _ => 0.0,
        }
    }

    /// The source's own frame rate, if it has one.
    pub fn fps(&self) -> Option<f32> {
        match self {
            FrameSource::File(timeline) => Some(timeline.fps()),
            _ => None,
        }
    }

    pub fn live_mut(&mut self) -> Option<&mut LiveSource> {
        match self {
            FrameSource::Live(live) => Some(live),
            _ => None,
        }
    }

    pub fn live(&self) -> Option<&LiveSource> {
        match self {
            FrameSource::Live(live) => Some(live),
            _ => None,
        }
    }
}

/// The socket server's events folded into one face, with what arrived so far.
pub struct LiveSource {
    server: SocketServer,
    state: FaceState,
    mirror_lips: bool,
    /// The head's viseme and expression definitions.
    high_level: HighLevel,
    /// Clients connected now.
    connected: usize,
    /// Since the last client left (or since the start, before any came).
    idle_since: Instant,
    pub stats: LiveStats,
}

/// What live input has done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LiveStats {
    /// Frames received from all clients.
    pub received: usize,
    /// Clients that connected.
    pub clients: u64,
    /// When the first frame arrived.
    pub first_frame: Option<Instant>,
}

/// One event taken from the server.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Received {
    /// A frame was applied to the face; it arrived at that instant.
    Frame(Instant),
    /// A client came or went.
    Client,
    /// Nothing arrived in the time allowed.
    Nothing,
}

impl LiveSource {
    pub fn new(server: SocketServer, policy: MaskedPolicy, mirror_lips: bool) -> LiveSource {
        LiveSource {
            server,
            state: FaceState::new(policy),
            mirror_lips,
            high_level: HighLevel::faplay().clone(),
            connected: 0,
            idle_since: Instant::now(),
            stats: LiveStats::default(),
        }
    }

    /// Plays FAP 1 and 2 with a head's definitions ([`crate::rig::Rig::high_level`]) instead
    /// of faplay's.
    pub fn with_high_level(mut self, high_level: HighLevel) -> LiveSource {
        self.high_level = high_level;
        self
    }

    pub fn server(&self) -> &SocketServer {
        &self.server
    }

    /// The merged face now: lips mirrored if asked, then the viseme and expression added
    /// (as for files, [`crate::fap::resolve`]).
    pub fn values(&self) -> FapValues {
        let mut v = self.state.values;
        if self.mirror_lips {
            mirror_lips(&mut v);
        }
        self.high_level.add_to(
            &mut v,
            self.state.viseme.as_ref(),
            self.state.expression.as_ref(),
        );
        v
    }

    /// Takes one event, waiting at most `wait`.
    pub fn receive(&mut self, wait: Duration) -> Received {
        let event = if wait.is_zero() {
            self.server.events().try_recv().ok()
        } else {
            self.server.events().recv_timeout(wait).ok()
        };
        match event {
            None => Received::Nothing,
            Some(event) => self.apply(event),
        }
    }

    /// Applies everything that has arrived, without waiting; returns how many frames.
    pub fn drain(&mut self) -> usize {
        let mut frames = 0;
        while let Ok(event) = self.server.events().try_recv() {
            frames += matches!(self.apply(event), Received::Frame(_)) as usize;
        }
        frames
    }

    fn apply(&mut self, event: Event) -> Received {
        match event {
            Event::Connected { .. } => {
                self.connected += 1;
                self.stats.clients += 1;
                Received::Client
            }
            Event::Disconnected { .. } => {
                self.connected = self.connected.saturating_sub(1);
                self.idle_since = Instant::now();
                Received::Client
            }
            Event::Frame { frame, .. } => {
                let arrived = Instant::now();
                self.stats.received += 1;
                self.stats.first_frame.get_or_insert(arrived);
                self.state.apply(&frame);
                Received::Frame(arrived)
            }
        }
    }

    /// No client connected for at least `idle`.
    pub fn idle_for(&self, idle: Duration, now: Instant) -> bool {
        self.connected == 0 && now.saturating_duration_since(self.idle_since) >= idle
    }

    /// Stops accepting and reading; frames already queued can still be received.
    pub fn shutdown(&mut self) {
        self.server.shutdown();
    }
}
