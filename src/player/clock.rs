//! The playback clock: which stream time the window shows now.
//!
//! Stream time is computed from the instant of the last play, pause or seek plus the time
//! elapsed since then, never by summing frame deltas, so it cannot drift however irregular
//! the frames are. Every method takes `now` so tests drive the clock without sleeping.

use std::time::{Duration, Instant};

/// A looping, pausable stream clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Loop period in seconds; 0 (or not finite) pins the time at 0.
    period: f64,
    /// Stream time at `since` (already wrapped into the period).
    base: f64,
    /// When playing: the instant `base` was taken. `None`: paused at `base`.
    since: Option<Instant>,
}

impl Clock {
    /// Playing from stream time 0 at `now`, looping every `period` seconds.
    pub fn playing(period: f64, now: Instant) -> Clock {
        Clock {
            period: sane_period(period),
            base: 0.0,
            since: Some(now),
        }
    }

    /// Paused at stream time 0.
    pub fn paused(period: f64) -> Clock {
        Clock {
            period: sane_period(period),
            base: 0.0,
            since: None,
        }
    }

    pub fn period(&self) -> f64 {
        self.period
    }

    pub fn is_playing(&self) -> bool {
        self.since.is_some()
    }

    /// Stream time at `now`, in `0..period` (0 when the period is 0). An instant before the
    /// last play or seek counts as that instant.
    pub fn time(&self, now: Instant) -> f64 {
        match self.since {
            Some(since) => self.wrap(self.base + elapsed(since, now).as_secs_f64()),
            None => self.base,
        }
    }

    /// Stops at the time shown at `now`; pausing a paused clock changes nothing.
    pub fn pause(&mut self, now: Instant) {
        if self.since.is_some() {
            self.base = self.time(now);
            self.since = None;
        }
    }

    /// Plays on from the paused time; resuming a playing clock changes nothing.
    pub fn resume(&mut self, now: Instant) {
        if self.since.is_none() {
            self.since = Some(now);
        }
    }

    pub fn toggle(&mut self, now: Instant) {
        if self.is_playing() {
            self.pause(now)
        } else {
            self.resume(now)
        }
    }

    /// Jumps to stream time `t` (wrapped into the period), keeping play or pause.
    pub fn seek(&mut self, t: f64, now: Instant) {
        self.base = if t.is_finite() { self.wrap(t) } else { 0.0 };
        if self.since.is_some() {
            self.since = Some(now);
        }
    }

    /// Pauses and moves by `frames` whole stream frames of `1 / fps` seconds, landing on the
    /// frame grid: from between two frames, +1 goes to the next frame and −1 to the previous
    /// one; from a frame, ±1 goes to its neighbours. Wraps around the period.
    pub fn step(&mut self, frames: i64, fps: f32, now: Instant) {
        self.pause(now);
        if !(fps.is_finite() && fps > 0.0) || self.period == 0.0 {
            return;
        }
        let fps = fps as f64;
        // NOTE: 1e-6 frame absorbs the rounding of k / fps so a time on the grid counts as on it.
        let x = self.base * fps;
        let here = if frames >= 0 {
            (x + 1e-6).floor()
        } else {
            (x - 1e-6).ceil()
        };
        let k = here + frames as f64;
        self.base = self.wrap(k / fps);
    }

    fn wrap(&self, t: f64) -> f64 {
        if self.period == 0.0 {
            return 0.0;
        }
        let w = t.rem_euclid(self.period);
        // rem_euclid of a tiny negative number can round up to the period itself.
        if w >= self.period { 0.0 } else { w }
    }
}

fn sane_period(period: f64) -> f64 {
    if period.is_finite() && period > 0.0 {
        period
    } else {
        0.0
    }
}

fn elapsed(since: Instant, now: Instant) -> Duration {
    now.saturating_duration_since(since)
}

/// Frames per second measured over windows of about one second.
#[derive(Debug, Clone, Copy)]
pub struct RateMeter {
    start: Instant,
    frames: u32,
}

impl RateMeter {
    pub fn new(now: Instant) -> RateMeter {
        RateMeter {
            start: now,
            frames: 0,
        }
    }

    /// Counts one frame; once a second has passed, returns the rate over it and starts anew.
    pub fn frame(&mut self, now: Instant) -> Option<f64> {
        self.frames += 1;
        let dt = elapsed(self.start, now).as_secs_f64();
        if dt < 1.0 {
            return None;
        }
        let rate = self.frames as f64 / dt;
        *self = RateMeter::new(now);
        Some(rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(t0: Instant, ms: u64) -> Instant {
        t0 + Duration::from_millis(ms)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn plays_in_real_time_and_loops_over_the_period() {
        let t0 = Instant::now();
        let c = Clock::playing(2.0, t0);
        assert!(c.is_playing());
        assert!(close(c.time(t0), 0.0));
        assert!(close(c.time(ms(t0, 750)), 0.75));
        assert!(close(c.time(ms(t0, 2500)), 0.5));
        assert!(close(c.time(ms(t0, 20_250)), 0.25));
        // An instant before the start counts as the start.
        assert!(close(
            c.time(t0.checked_sub(Duration::from_secs(1)).unwrap_or(t0)),
            0.0
        ));
    }

    #[test]
    fn time_comes_from_the_last_anchor_not_from_summed_deltas() {
        let t0 = Instant::now();
        let c = Clock::playing(1000.0, t0);
        // Asking a million times at odd instants changes nothing: the clock is read, not stepped.
        let mut last = 0.0;
        for k in 1..=1_000_000u64 {
            last = c.time(t0 + Duration::from_nanos(k * 1_000_003));
        }
        assert!(close(last, 1_000_000.0 * 1_000_003e-9 % 1000.0), "{last}");
    }

    #[test]
    fn pause_holds_the_time_and_resume_plays_on_from_it() {
        let t0 = Instant::now();
        let mut c = Clock::playing(10.0, t0);
        c.pause(ms(t0, 1200));
        assert!(!c.is_playing());
        assert!(close(c.time(ms(t0, 5000)), 1.2));
        c.pause(ms(t0, 6000)); // paused already: nothing moves
        assert!(close(c.time(ms(t0, 7000)), 1.2));
        c.resume(ms(t0, 8000));
        assert!(close(c.time(ms(t0, 8500)), 1.7));
        c.resume(ms(t0, 9000)); // playing already: no re-anchor
        assert!(close(c.time(ms(t0, 9000)), 2.2));
        c.toggle(ms(t0, 9100));
        assert!(!c.is_playing() && close(c.time(ms(t0, 9999)), 2.3));
        c.toggle(ms(t0, 10_000));
        assert!(c.is_playing() && close(c.time(ms(t0, 10_100)), 2.4));
    }

    #[test]
    fn seek_wraps_and_keeps_play_or_pause() {
        let t0 = Instant::now();
        let mut c = Clock::playing(4.0, t0);
        c.seek(5.0, ms(t0, 3000));
        assert!(c.is_playing() && close(c.time(ms(t0, 3500)), 1.5));
        c.seek(-1.0, ms(t0, 4000));
        assert!(close(c.time(ms(t0, 4000)), 3.0));
        c.pause(ms(t0, 4000));
        c.seek(2.5, ms(t0, 6000));
        assert!(!c.is_playing() && close(c.time(ms(t0, 9000)), 2.5));
        c.seek(f64::NAN, ms(t0, 9000));
        assert!(close(c.time(ms(t0, 9000)), 0.0));
    }

    #[test]
    fn step_pauses_on_whole_frames_and_wraps() {
        let t0 = Instant::now();
        // 11 frames at 10 fps: times 0.0..=1.0, loop period 1.0.
        let mut c = Clock::playing(1.0, t0);
        c.step(1, 10.0, ms(t0, 350));
        assert!(!c.is_playing());
        assert!(close(c.time(ms(t0, 900)), 0.4), "{}", c.time(t0));
        c.step(1, 10.0, ms(t0, 900));
        assert!(close(c.time(t0), 0.5));
        c.step(-1, 10.0, t0);
        assert!(close(c.time(t0), 0.4));
        c.step(-4, 10.0, t0);
        assert!(close(c.time(t0), 0.0));
        c.step(-1, 10.0, t0);
        assert!(close(c.time(t0), 0.9), "{}", c.time(t0));
        c.step(1, 10.0, t0);
        assert!(close(c.time(t0), 0.0), "{}", c.time(t0));
        c.step(23, 10.0, t0);
        assert!(close(c.time(t0), 0.3), "{}", c.time(t0));
        // From between frames, −1 lands on the frame before.
        let mut c = Clock::playing(1.0, t0);
        c.step(-1, 10.0, ms(t0, 350));
        assert!(close(c.time(t0), 0.3), "{}", c.time(t0));
        // Stepping 0 frames pauses without moving off the grid point below.
        c.resume(t0);
        c.step(0, 10.0, ms(t0, 50));
        assert!(close(c.time(t0), 0.3), "{}", c.time(t0));
    }

    #[test]
    fn a_zero_period_is_always_time_zero() {
        let t0 = Instant::now();
        for period in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut c = Clock::playing(period, t0);
            assert_eq!(c.time(ms(t0, 12_345)), 0.0);
            c.seek(3.0, t0);
            c.step(5, 25.0, t0);
            assert_eq!(c.time(ms(t0, 99)), 0.0);
            c.resume(t0);
            assert_eq!(c.time(ms(t0, 1000)), 0.0);
        }
        let c = Clock::paused(3.0);
        assert!(!c.is_playing() && c.time(t0) == 0.0 && c.period() == 3.0);
    }

    #[test]
    fn the_rate_meter_reports_once_a_second() {
        let t0 = Instant::now();
        let mut m = RateMeter::new(t0);
        let mut reports = Vec::new();
        for k in 1..=50u64 {
            if let Some(r) = m.frame(ms(t0, k * 40)) {
                reports.push(r);
            }
        }
        assert_eq!(reports.len(), 2, "{reports:?}");
        assert!(
            reports.iter().all(|r| (r - 25.0).abs() < 1e-9),
            "{reports:?}"
        );
    }
}
