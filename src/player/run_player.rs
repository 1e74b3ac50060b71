//! The one player loop: a frame source sampled on a schedule, each due frame rendered once
//! and pushed into every sink. `render`, `render --listen` and the window's recorder are
//! this loop with different sources, schedules and sinks; the window drives [`Player::next`]
//! from its redraws instead of [`run_player`]'s `while`.

use super::frame_schedule::Schedule;
use super::frame_sink::{FrameSink, SinkError};
use super::frame_source::{FrameSource, Received};
use crate::fat::FapValues;
use crate::progress::Progress;
use image::RgbaImage;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The schedule is exhausted (a file's last frame).
    End,
    /// The frame limit was reached.
    Frames,
    /// No client connected for the idle time.
    Idle,
    /// The caller's stop flag (Ctrl-C, SIGTERM, a closed window).
    Interrupt,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::End => "end of stream",
            StopReason::Frames => "frames",
            StopReason::Idle => "idle",
            StopReason::Interrupt => "interrupt",
        })
    }
}

/// A frame that is due now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Due {
    pub index: usize,
    /// Stream time shown, seconds (for live input: seconds since the first frame).
    pub t: f64,
    /// FAP values in their FAPU.
    pub values: FapValues,
    /// When the live frame this image shows arrived (one image per input).
    pub arrived: Option<Instant>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    Frame(Due),
    /// Nothing due yet.
    Wait,
    Done(StopReason),
}

/// The player's state: where the schedule stands and what the source has given.
pub struct Player {
    pub source: FrameSource,
    schedule: Schedule,
    /// Stop after this many images.
    pub max_frames: Option<usize>,
    /// Live input: stop after this long with no client connected.
    pub idle: Option<Duration>,
    index: usize,
    /// Start of the wall-clock schedule for sources other than live input (which starts at
    /// its first frame).
    start: Option<Instant>,
    /// Set once stopping: queued live frames are still shown, one image each.
    draining: Option<StopReason>,
}

impl Player {
    pub fn new(source: FrameSource, schedule: Schedule) -> Player {
        Player {
            source,
            schedule,
            max_frames: None,
            idle: None,
            index: 0,
            start: None,
            draining: None,
        }
    }

    /// Images taken so far.
    pub fn frames(&self) -> usize {
        self.index
    }

    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Images this run will take, when that is known beforehand.
    pub fn planned(&self) -> Option<usize> {
        let n = match &self.schedule {
            Schedule::Fixed(times) => Some(times.len()),
            _ => None,
        };
        match (n, self.max_frames) {
            (Some(n), Some(m)) => Some(n.min(m)),
            (n, m) => n.or(m),
        }
    }

    /// The next due frame, waiting at most `wait` for live input; `stop` ends the run (live
    /// frames already received are still shown when one image per input is taken).
    pub fn next(&mut self, now: Instant, wait: Duration, stop: &AtomicBool) -> Next {
        if self.max_frames.is_some_and(|m| self.index >= m) {
            return Next::Done(StopReason::Frames);
        }
        if let Some(reason) = self.draining {
            return self.drain_one(reason);
        }
        if stop.load(Ordering::SeqCst) {
            return self.stopping(StopReason::Interrupt);
        }
        match &self.schedule {
            Schedule::Fixed(times) => match times.get(self.index) {
                Some(&t) => self.due(t, None),
                None => Next::Done(StopReason::End),
            },
            Schedule::EveryInput => {
                let deadline = now + wait;
                loop {
                    let left = deadline.saturating_duration_since(Instant::now());
                    let Some(live) = self.source.live_mut() else {
                        return Next::Done(StopReason::End);
                    };
                    match live.receive(left) {
                        Received::Frame(arrived) => return self.live_due(Some(arrived)),
                        Received::Client => continue,
                        Received::Nothing => return self.idle_or_wait(),
                    }
                }
            }
            &Schedule::Wall { fps } => {
                // The clock starts at the first call, or for live input at its first frame.
                let start = match self.source.live() {
                    None => *self.start.get_or_insert(now),
                    Some(live) => match live.stats.first_frame {
                        Some(first) => first,
                        None => return self.receive_for(wait),
                    },
                };
                let t = self.index as f64 / fps as f64;
                let due = start + Duration::from_secs_f64(t);
                if now < due {
                    return self.receive_for(wait.min(due - now));
                }
                // The newest state: when rendering lags the rate, due frames follow each
                // other with no wait in which input would otherwise be read.
                if let Some(live) = self.source.live_mut() {
                    live.drain();
                }
                self.due(t, None)
            }
        }
    }

    /// Live input: takes what arrives within `wait` (the face changes; no image is due).
    fn receive_for(&mut self, wait: Duration) -> Next {
        match self.source.live_mut() {
            Some(live) => {
                let _ = live.receive(wait);
                self.idle_or_wait()
            }
            None => {
                std::thread::sleep(wait);
                Next::Wait
            }
        }
    }

    fn idle_or_wait(&mut self) -> Next {
        let idle = self.idle;
        match self.source.live() {
            Some(live) if idle.is_some_and(|d| live.idle_for(d, Instant::now())) => {
                self.stopping(StopReason::Idle)
            }
            _ => Next::Wait,
        }
    }

    /// Stops taking input; with one image per input, what was queued is still shown.
    fn stopping(&mut self, reason: StopReason) -> Next {
        match (self.source.live_mut(), &self.schedule) {
            (Some(live), Schedule::EveryInput) => {
                live.shutdown();
                self.draining = Some(reason);
                self.drain_one(reason)
            }
            (Some(live), _) => {
                live.shutdown();
                Next::Done(reason)
            }
            _ => Next::Done(reason),
        }
    }

    fn drain_one(&mut self, reason: StopReason) -> Next {
        loop {
            let Some(live) = self.source.live_mut() else {
                return Next::Done(reason);
            };
            match live.receive(Duration::ZERO) {
                Received::Frame(arrived) => return self.live_due(Some(arrived)),
                Received::Client => continue,
                Received::Nothing => return Next::Done(reason),
            }
        }
    }

    fn live_due(&mut self, arrived: Option<Instant>) -> Next {
        let t = match (
            self.source.live().and_then(|l| l.stats.first_frame),
            arrived,
        ) {
            (Some(first), Some(a)) => a.saturating_duration_since(first).as_secs_f64(),
            _ => 0.0,
        };
        self.due(t, arrived)
    }

    fn due(&mut self, t: f64, arrived: Option<Instant>) -> Next {
        let due = Due {
            index: self.index,
            t,
            values: self.source.values(t),
            arrived,
        };
        self.index += 1;
        Next::Frame(due)
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerReport {
    pub frames: usize,
    pub stopped_by: StopReason,
    /// Arrival → image handed to the sinks, per image of live input (one image per input).
    pub latencies: Vec<Duration>,
    /// Live input: frames received and clients that connected.
    pub received: usize,
    pub clients: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum PlayerError {
    #[error(transparent)]
    Sink(#[from] SinkError),
    /// Rendering failed; the renderer's error with its exit code.
    #[error("{message}")]
    Render { message: String, exit_code: i32 },
}

impl crate::exit::ExitCode for PlayerError {
    fn exit_code(&self) -> i32 {
        match self {
            PlayerError::Sink(e) => e.exit_code(),
            PlayerError::Render { exit_code, .. } => *exit_code,
        }
    }
}

impl PlayerError {
    /// A renderer's error, keeping its exit code.
    pub fn render<E: std::fmt::Display + crate::exit::ExitCode>(e: E) -> PlayerError {
        PlayerError::Render {
            exit_code: e.exit_code(),
            message: e.to_string(),
        }
    }
}

/// Turns FAP values into images, possibly with frames in flight: `submit` starts a frame,
/// `take` waits for the oldest one started and returns its image.
pub trait FrameRenderer {
    /// How many frames may be submitted before the oldest is taken (1: one at a time).
    fn in_flight(&self) -> usize {
        1
    }
    /// Starts the frame of `values` (each FAP in its FAPU).
    fn submit(&mut self, values: &FapValues) -> Result<(), PlayerError>;
    /// The oldest submitted frame's image.
    fn take(&mut self) -> Result<RgbaImage, PlayerError>;
}

/// A render function as a [`FrameRenderer`] with one frame in flight.
struct OneAtATime<'f> {
    render: &'f mut dyn FnMut(&FapValues) -> Result<RgbaImage, PlayerError>,
    done: Option<RgbaImage>,
}

impl FrameRenderer for OneAtATime<'_> {
    fn submit(&mut self, values: &FapValues) -> Result<(), PlayerError> {
        self.done = Some((self.render)(values)?);
        Ok(())
    }

    fn take(&mut self) -> Result<RgbaImage, PlayerError> {
        Ok(self.done.take().expect("take follows submit"))
    }
}

/// Runs `player` to its end: every due frame is rendered once by `render` and pushed into
/// every sink. Sinks are finished whatever happens (frames already written are kept; a
/// video is completed only when the run is). Reports progress as frames done.
pub fn run_player(
    player: &mut Player,
    render: &mut dyn FnMut(&FapValues) -> Result<RgbaImage, PlayerError>,
    sinks: Vec<Box<dyn FrameSink>>,
    stop: &AtomicBool,
    progress: &dyn Fn(Progress),
) -> Result<PlayerReport, PlayerError> {
    let mut renderer = OneAtATime { render, done: None };
    run_player_with(player, &mut renderer, sinks, stop, progress)
}

/// [`run_player`] with a renderer that may keep frames in flight. Only a fixed schedule
/// (offline rendering) keeps more than one: there every frame is known ahead, while live
/// input and the wall clock want each image as soon as its values are.
pub fn run_player_with(
    player: &mut Player,
    renderer: &mut dyn FrameRenderer,
    sinks: Vec<Box<dyn FrameSink>>,
    stop: &AtomicBool,
    progress: &dyn Fn(Progress),
) -> Result<PlayerReport, PlayerError> {
    let mut sinks = sinks;
    let total = player.planned().unwrap_or(0) as u64;
    let depth = match player.schedule() {
        Schedule::Fixed(_) => renderer.in_flight().max(1),
        _ => 1,
    };
    let mut latencies = Vec::new();
    let mut pending: std::collections::VecDeque<Due> = std::collections::VecDeque::new();
    // NOTE: 20 ms bounds how late a stop flag or an idle timeout is noticed.
    let poll = Duration::from_millis(20);
    let result = (|| -> Result<StopReason, PlayerError> {
        let mut emit = |due: Due, renderer: &mut dyn FrameRenderer| {
            let image = Arc::new(renderer.take()?);
            for sink in sinks.iter_mut() {
                sink.push(due.index, &image)?;
            }
            if let Some(arrived) = due.arrived {
                latencies.push(arrived.elapsed());
            }
            progress(Progress {
                task: "render",
                stage: "frames",
                done: due.index as u64 + 1,
                total,
            });
            Ok::<(), PlayerError>(())
        };
        loop {
            match player.next(Instant::now(), poll, stop) {
                Next::Done(reason) => {
                    while let Some(due) = pending.pop_front() {
                        emit(due, renderer)?;
                    }
                    return Ok(reason);
                }
                // Only a fixed schedule keeps frames pending, and it never waits.
                Next::Wait => {}
                Next::Frame(due) => {
                    renderer.submit(&due.values)?;
                    pending.push_back(due);
                    while pending.len() >= depth {
                        let due = pending.pop_front().expect("not empty");
                        emit(due, renderer)?;
                    }
                }
            }
        }
    })();
    let complete = result.is_ok();
    let mut finished = Ok(());
    for sink in sinks.drain(..) {
        let r = sink.finish(complete);
        if finished.is_ok() {
            finished = r;
        }
    }
    let stopped_by = result?;
    finished?;
    let stats = player.source.live().map(|l| l.stats).unwrap_or_default();
    Ok(PlayerReport {
        frames: player.frames(),
        stopped_by,
        latencies,
        received: stats.received,
        clients: stats.clients,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fap::{FapStream, MaskedPolicy, Timeline, decode_all};
    use crate::player::{LiveSource, ServerOptions, SocketServer};
    use std::io::Write;
    use std::sync::Mutex;

    /// Records what it was given; `complete` as finished.
    #[derive(Clone, Default)]
    struct Recorder {
        frames: Arc<Mutex<Vec<(usize, u8)>>>,
        finished: Arc<Mutex<Option<bool>>>,
    }

    impl FrameSink for Recorder {
        fn push(&mut self, index: usize, image: &Arc<RgbaImage>) -> Result<(), SinkError> {
            self.frames
                .lock()
                .unwrap()
                .push((index, image.get_pixel(0, 0)[0]));
            Ok(())
        }
        fn finish(self: Box<Self>, complete: bool) -> Result<(), SinkError> {
            *self.finished.lock().unwrap() = Some(complete);
            Ok(())
        }
    }

    /// A renderer that paints open_jaw / 10 into the pixel, so sinks can tell frames.
    fn paint(values: &FapValues) -> Result<RgbaImage, PlayerError> {
        let jaw = values[crate::mpeg4::fap_slot("open_jaw").unwrap()];
        let v = (jaw / 10.0).round().clamp(0.0, 255.0) as u8;
        Ok(RgbaImage::from_pixel(1, 1, image::Rgba([v, 0, 0, 255])))
    }

    fn jaw_stream() -> FapStream {
        // Three frames at 10 fps: open_jaw 0, 100, 200.
        let text = "2.1 jaw 10 3\n".to_string()
            + &(0..3)
                .map(|k| {
                    let mut mask = vec!["0"; 68];
                    mask[crate::mpeg4::fap_slot("open_jaw").unwrap()] = "1";
                    format!("{}\n{k} {}\n", mask.join(" "), 100 * k)
                })
                .collect::<String>();
        decode_all(text.as_bytes(), "jaw.fap").unwrap()
    }

    fn run(player: &mut Player, sink: &Recorder) -> PlayerReport {
        run_player(
            player,
            &mut paint,
            vec![Box::new(sink.clone()), Box::new(sink.clone())],
            &AtomicBool::new(false),
            &crate::progress::no_progress,
        )
        .unwrap()
    }

    #[test]
    fn a_fixed_schedule_renders_each_time_once_into_every_sink_in_order() {
        let timeline = Timeline::new(&jaw_stream(), MaskedPolicy::Hold, false, None);
        let times = super::super::frame_schedule(&timeline, Some(20.0), 0, None);
        assert_eq!(times.len(), 5, "0, 0.05, …, 0.2 s");
        let mut player = Player::new(FrameSource::File(timeline), Schedule::Fixed(times));
        let sink = Recorder::default();
        let report = run(&mut player, &sink);
        assert_eq!((report.frames, report.stopped_by), (5, StopReason::End));
        let frames = sink.frames.lock().unwrap().clone();
        // Two sinks, each frame once, interpolated halfway between stream frames.
        let expected: Vec<(usize, u8)> = [0u8, 5, 10, 15, 20]
            .iter()
            .enumerate()
            .flat_map(|(i, &v)| [(i, v), (i, v)])
            .collect();
        assert_eq!(frames, expected);
        assert_eq!(*sink.finished.lock().unwrap(), Some(true));
    }

    /// A renderer with two frames in flight that paints like `paint` and logs its calls.
    struct TwoInFlight {
        queue: std::collections::VecDeque<RgbaImage>,
        log: Vec<char>,
        most: usize,
    }

    impl FrameRenderer for TwoInFlight {
        fn in_flight(&self) -> usize {
            2
        }
        fn submit(&mut self, values: &FapValues) -> Result<(), PlayerError> {
            self.queue.push_back(paint(values)?);
            self.most = self.most.max(self.queue.len());
            self.log.push('s');
            Ok(())
        }
        fn take(&mut self) -> Result<RgbaImage, PlayerError> {
            self.log.push('t');
            Ok(self.queue.pop_front().unwrap())
        }
    }

    #[test]
    fn frames_in_flight_reach_the_sinks_in_order_each_once_and_none_is_left_behind() {
        let timeline = Timeline::new(&jaw_stream(), MaskedPolicy::Hold, false, None);
        let times = super::super::frame_schedule(&timeline, Some(20.0), 0, None);
        let mut player = Player::new(FrameSource::File(timeline), Schedule::Fixed(times));
        let sink = Recorder::default();
        let mut renderer = TwoInFlight {
            queue: Default::default(),
            log: Vec::new(),
            most: 0,
        };
        let report = run_player_with(
            &mut player,
            &mut renderer,
            vec![Box::new(sink.clone())],
            &AtomicBool::new(false),
            &crate::progress::no_progress,
        )
        .unwrap();
        assert_eq!(report.frames, 5);
        let frames = sink.frames.lock().unwrap().clone();
        assert_eq!(frames, [(0, 0), (1, 5), (2, 10), (3, 15), (4, 20)]);
        // The second frame is submitted before the first is taken; the last two are taken
        // at the end of the stream.
        assert_eq!(renderer.log.iter().collect::<String>(), "sststststt");
        assert_eq!(renderer.most, 2);
        assert_eq!(*sink.finished.lock().unwrap(), Some(true));
    }

    #[test]
    fn live_input_keeps_one_frame_in_flight_whatever_the_renderer_allows() {
        let mut player = Player::new(FrameSource::Neutral, Schedule::Wall { fps: 1000.0 });
        player.max_frames = Some(3);
        let mut renderer = TwoInFlight {
            queue: Default::default(),
            log: Vec::new(),
            most: 0,
        };
        run_player_with(
            &mut player,
            &mut renderer,
            vec![Box::new(Recorder::default())],
            &AtomicBool::new(false),
            &crate::progress::no_progress,
        )
        .unwrap();
        assert_eq!(renderer.log.iter().collect::<String>(), "ststst");
        assert_eq!(renderer.most, 1);
    }

    #[test]
    fn a_failed_render_finishes_the_sinks_as_incomplete_and_reports_its_exit_code() {
        let mut player = Player::new(FrameSource::Neutral, Schedule::Fixed(vec![0.0; 3]));
        let sink = Recorder::default();
        let mut calls = 0;
        let mut render = |v: &FapValues| {
            calls += 1;
            if calls == 2 {
                return Err(PlayerError::Render {
                    message: "device lost".into(),
                    exit_code: crate::exit::GPU,
                });
            }
            paint(v)
        };
        let err = run_player(
            &mut player,
            &mut render,
            vec![Box::new(sink.clone())],
            &AtomicBool::new(false),
            &crate::progress::no_progress,
        )
        .unwrap_err();
        use crate::exit::ExitCode;
        assert_eq!(err.exit_code(), crate::exit::GPU);
        assert_eq!(
            sink.frames.lock().unwrap().len(),
            1,
            "the first frame was kept"
        );
        assert_eq!(*sink.finished.lock().unwrap(), Some(false));
    }

    #[test]
    fn a_wall_clock_schedule_takes_frames_at_its_rate() {
        let mut player = Player::new(FrameSource::Neutral, Schedule::Wall { fps: 50.0 });
        player.max_frames = Some(4);
        let start = Instant::now();
        let report = run(&mut player, &Recorder::default());
        assert_eq!((report.frames, report.stopped_by), (4, StopReason::Frames));
        // Frame 3 is due 60 ms after frame 0.
        assert!(
            start.elapsed() >= Duration::from_millis(60),
            "{:?}",
            start.elapsed()
        );
    }

    fn live_player(schedule: Schedule) -> (Player, std::net::SocketAddr) {
        let server =
            SocketServer::bind("127.0.0.1:0".parse().unwrap(), ServerOptions::default()).unwrap();
        let addr = server.local_addr();
        let source = FrameSource::Live(LiveSource::new(server, MaskedPolicy::Hold, false));
        (Player::new(source, schedule), addr)
    }

    fn send_jaws(addr: std::net::SocketAddr, jaws: &[u32]) {
        let mut s = std::net::TcpStream::connect(addr).unwrap();
        for j in jaws {
            writeln!(s, "{{\"faps\": {{\"open_jaw\": {j}}}}}").unwrap();
        }
    }

    #[test]
    fn one_image_per_input_shows_the_face_right_after_each_frame() {
        let (mut player, addr) = live_player(Schedule::EveryInput);
        player.max_frames = Some(3);
        send_jaws(addr, &[100, 200, 300]);
        let sink = Recorder::default();
        let report = run(&mut player, &sink);
        assert_eq!((report.frames, report.received), (3, 3));
        let values: Vec<u8> = sink.frames.lock().unwrap().iter().map(|f| f.1).collect();
        assert_eq!(values, [10, 10, 20, 20, 30, 30]);
        assert_eq!(report.latencies.len(), 3);
    }

    #[test]
    fn a_stop_still_shows_every_frame_already_received() {
        let (mut player, addr) = live_player(Schedule::EveryInput);
        send_jaws(addr, &[10, 20, 30, 40]);
        // Wait until the server has queued all four, then stop before the loop starts.
        let deadline = Instant::now() + Duration::from_secs(10);
        while player.source.live().unwrap().server().stats().frames < 4 {
            assert!(Instant::now() < deadline, "frames never arrived");
            std::thread::sleep(Duration::from_millis(5));
        }
        let sink = Recorder::default();
        let report = run_player(
            &mut player,
            &mut paint,
            vec![Box::new(sink.clone())],
            &AtomicBool::new(true),
            &crate::progress::no_progress,
        )
        .unwrap();
        assert_eq!(
            (report.frames, report.stopped_by),
            (4, StopReason::Interrupt)
        );
    }

    #[test]
    fn regression_a_lagging_wall_clock_recording_still_shows_the_newest_live_state() {
        // 1000 fps cannot be kept up with, so every call finds a frame due: before the fix
        // no input was ever read between them and the face stayed as the first frame left it.
        let (mut player, addr) = live_player(Schedule::Wall { fps: 1000.0 });
        send_jaws(addr, &[100]);
        let stop = AtomicBool::new(false);
        let deadline = Instant::now() + Duration::from_secs(10);
        while player.source.live().unwrap().stats.first_frame.is_none() {
            assert!(Instant::now() < deadline, "no frame arrived");
            let _ = player.next(Instant::now(), Duration::from_millis(10), &stop);
        }
        send_jaws(addr, &[200, 300]);
        while player.source.live().unwrap().server().stats().frames < 3 {
            assert!(Instant::now() < deadline, "frames never arrived");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(5));
        let Next::Frame(due) = player.next(Instant::now(), Duration::ZERO, &stop) else {
            panic!("a frame is due at 1000 fps");
        };
        assert_eq!(
            due.values[crate::mpeg4::fap_slot("open_jaw").unwrap()],
            300.0
        );
    }

    #[test]
    fn live_input_stops_after_the_idle_time_with_no_client() {
        let (mut player, addr) = live_player(Schedule::EveryInput);
        player.idle = Some(Duration::from_millis(100));
        send_jaws(addr, &[50]);
        let report = run(&mut player, &Recorder::default());
        assert_eq!((report.frames, report.stopped_by), (1, StopReason::Idle));
        assert_eq!(report.clients, 1);
    }
}
