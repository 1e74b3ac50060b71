//! Which stream time each output image shows.

use crate::fap::Timeline;

/// Stream times of the images to render: frame `k` shows `t_start + k / fps`, for every time
/// inside the stream, where `t_start` is the time of the stream's `start`-th frame. `fps`
/// `None` renders at the stream's own rate (exactly its frame times). At most `max` images.
pub fn frame_schedule(
    timeline: &Timeline,
    fps: Option<f32>,
    start: usize,
    max: Option<usize>,
) -> Vec<f64> {
    let times = timeline.times();
    if times.is_empty() {
        return vec![0.0];
    }
    let start = start.min(times.len() - 1);
    let limit = max.unwrap_or(usize::MAX);
    match fps {
        None => times[start..].iter().copied().take(limit).collect(),
        Some(fps) => {
            let (t0, end) = (times[start], timeline.duration());
            // NOTE: 1e-9 s absorbs the rounding of k / fps so the last frame time is kept.
            let n = (((end - t0) * fps as f64) + 1e-9).floor() as usize + 1;
            (0..n.min(limit))
                .map(|k| t0 + k as f64 / fps as f64)
                .collect()
        }
    }
}

/// `times` (stream times at `fps` from the first image) cut or extended to cover `sound`
/// seconds: past the stream's end the face holds its last frame (the timeline clamps).
pub fn follow_sound(times: Vec<f64>, fps: f32, sound: f64) -> Vec<f64> {
    let t0 = times.first().copied().unwrap_or(0.0);
    // NOTE: 1e-9 s absorbs the rounding of a sound that ends on a frame.
    let n = ((sound.max(0.0) * fps as f64) - 1e-9).ceil().max(1.0) as usize;
    (0..n)
        .map(|k| match times.get(k) {
            Some(&t) => t,
            None => t0 + k as f64 / fps as f64,
        })
        .collect()
}

/// When the player takes an image.
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// Offline, fixed step: exactly these stream times (seconds), as fast as the sinks take
    /// them ([`frame_schedule`]).
    Fixed(Vec<f64>),
    /// One image for every frame live input delivers, showing the face right after it.
    EveryInput,
    /// Real time: image k when `k / fps` seconds of the monotonic clock have passed since the
    /// start (the first frame received, for live input), showing the state at that moment.
    Wall { fps: f32 },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_follows_a_longer_sound_holding_the_last_frame_and_is_cut_by_a_shorter_one() {
        let times = vec![1.0, 1.04, 1.08];
        let longer = follow_sound(times.clone(), 25.0, 0.2);
        assert_eq!(longer.len(), 5);
        assert!((longer[4] - 1.16).abs() < 1e-9, "{longer:?}");
        assert_eq!(follow_sound(times, 25.0, 0.05), vec![1.0, 1.04]);
    }
}
