//! The playback clock of a replay: simulated time advancing with the wall clock
//! times a speed, as in a video player (Space, Left/Right, Home/End, `[`/`]`, L).

use std::time::Instant;

pub struct Playback {
    /// The frames' simulated times, in order.
    times: Vec<f64>,
    /// Simulated time being shown, s.
    pub clock: f64,
    /// Simulated seconds per wall second.
    pub speed: f64,
    pub playing: bool,
    pub looping: bool,
    last: Option<Instant>,
}

/// The slowest and fastest speeds `[` and `]` reach.
const SPEEDS: (f64, f64) = (1.0 / 64.0, 64.0);

impl Playback {
    pub fn new(times: Vec<f64>) -> Self {
        Self {
            clock: times.first().copied().unwrap_or(0.0),
            times,
            speed: 1.0,
            playing: true,
            looping: false,
            last: None,
        }
    }

    fn start(&self) -> f64 {
        self.times.first().copied().unwrap_or(0.0)
    }

    fn end(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The position of the frame to show: the last at or before the clock.
    pub fn position(&self) -> usize {
        let eps = 1e-9 * (1.0 + self.end().abs());
        self.times
            .partition_point(|t| *t <= self.clock + eps)
            .saturating_sub(1)
    }

    /// Moves the clock on to `now`; at the end it wraps when looping, else stops.
    pub fn advance(&mut self, now: Instant) {
        let last = self.last.replace(now);
        if !self.playing {
            return;
        }
        if let Some(last) = last {
            self.clock += now.duration_since(last).as_secs_f64() * self.speed;
        }
        let (start, end) = (self.start(), self.end());
        if self.clock > end {
            if self.looping && end > start {
                self.clock = start + (self.clock - start) % (end - start);
            } else {
                self.clock = end;
                self.playing = false;
            }
        }
    }

    pub fn toggle(&mut self) {
        if !self.playing && self.position() + 1 >= self.times.len() {
            // Play at the end starts again, as players do.
            self.clock = self.start();
        }
        self.playing = !self.playing;
    }

    /// One frame forward (`+1`) or back (`-1`), pausing.
    pub fn step(&mut self, by: isize) {
        self.playing = false;
        let k = self.position() as isize + by;
        let k = k.clamp(0, self.times.len() as isize - 1) as usize;
        self.clock = self.times[k];
    }

    pub fn home(&mut self) {
        self.clock = self.start();
    }

    pub fn to_end(&mut self) {
        self.clock = self.end();
        self.playing = false;
    }

    /// Multiplies the speed by `factor` (within 1/64 to 64).
    pub fn scale_speed(&mut self, factor: f64) {
        self.speed = (self.speed * factor).clamp(SPEEDS.0, SPEEDS.1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn plays_steps_and_loops() {
        let mut p = Playback::new((0..10).map(|k| k as f64 * 0.1).collect());
        let t0 = Instant::now();
        p.advance(t0);
        assert_eq!(p.position(), 0);
        p.advance(t0 + Duration::from_millis(350));
        assert_eq!(p.position(), 3);
        p.scale_speed(2.0);
        p.advance(t0 + Duration::from_millis(450));
        assert_eq!(p.position(), 5);
        p.step(1);
        assert!(!p.playing);
        assert_eq!(p.position(), 6);
        p.step(-10);
        assert_eq!(p.position(), 0);
        p.to_end();
        assert_eq!(p.position(), 9);
        // At the end, play starts again from the beginning.
        p.toggle();
        assert!(p.playing);
        assert_eq!(p.position(), 0);
        // Without looping, playback stops at the last frame; with it, it wraps.
        p.advance(t0 + Duration::from_secs(10));
        p.advance(t0 + Duration::from_secs(20));
        assert_eq!((p.position(), p.playing), (9, false));
        p.looping = true;
        p.toggle();
        p.advance(t0 + Duration::from_secs(20) + Duration::from_millis(1050));
        assert!(p.playing);
        assert!(p.position() < 9, "{}", p.position());
    }
}
