//! Paths and the references that drive the robot along them.

use std::vec::Vec;

/// A rounded-corner L as a polyline: `straight` m along `x`, a left quarter
/// circle of `radius`, `straight` m along `y`; about 1 cm between points.
#[must_use]
pub fn rounded_l(straight: f64, radius: f64) -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    let n = (straight / 0.01).ceil() as usize;
    for i in 0..=n {
        p.push((straight * i as f64 / n as f64, 0.0));
    }
    let arc = (radius * core::f64::consts::FRAC_PI_2 / 0.01).ceil() as usize;
    for i in 1..=arc {
        let a = core::f64::consts::FRAC_PI_2 * i as f64 / arc as f64;
        p.push((straight + radius * a.sin(), radius * (1.0 - a.cos())));
    }
    for i in 1..=n {
        p.push((straight + radius, radius + straight * i as f64 / n as f64));
    }
    p
}

/// Section 5.1's step references: 0.3 m/s for 5 s, 0.314 m/s with
/// 0.628 rad/s for 2.5 s (a quarter circle of radius 0.5 m), 0.3 m/s for
/// 5 s: the rounded-corner L with 1.5 m straights, in 12.5 s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSchedule {
    /// `(duration s, v m/s, ω rad/s)` pieces.
    pub pieces: [(f64, f64, f64); 3],
}

impl ReferenceSchedule {
    /// The paper's schedule.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            pieces: [(5.0, 0.3, 0.0), (2.5, 0.314, 0.628), (5.0, 0.3, 0.0)],
        }
    }

    /// Total duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.pieces.iter().map(|p| p.0).sum()
    }

    /// `(v_ref, ω_ref)` at `t`; zero after the end.
    #[must_use]
    pub fn at(&self, t: f64) -> (f64, f64) {
        let mut start = 0.0;
        for &(d, v, w) in &self.pieces {
            if t < start + d {
                return (v, w);
            }
            start += d;
        }
        (0.0, 0.0)
    }

    /// The reference pose `(x, y, θ)` at `t`: the unicycle (eq. 1) driven
    /// by the references exactly (straight segments and circular arcs).
    #[must_use]
    pub fn pose(&self, t: f64) -> (f64, f64, f64) {
        let (mut x, mut y, mut th) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut left = t;
        for &(d, v, w) in &self.pieces {
            let dt = left.min(d);
            if dt <= 0.0 {
                break;
            }
            if w.abs() < 1e-12 {
                x += v * dt * th.cos();
                y += v * dt * th.sin();
            } else {
                let r = v / w;
                x += r * ((th + w * dt).sin() - th.sin());
                y -= r * ((th + w * dt).cos() - th.cos());
                th += w * dt;
            }
            left -= d;
        }
        (x, y, th)
    }
}

/// Pure pursuit (Coulter, 1992) on a polyline: steer towards the point a
/// lookahead distance ahead on the path, at a cruise speed that tapers to
/// zero over the last metre.
#[derive(Debug, Clone, PartialEq)]
pub struct PurePursuit {
    /// The path (m).
    pub path: Vec<(f64, f64)>,
    /// Lookahead distance (m).
    pub lookahead: f64,
    /// Cruise speed (m/s).
    pub speed: f64,
    progress: usize,
}

impl PurePursuit {
    /// A follower for `path`.
    #[must_use]
    pub fn new(path: Vec<(f64, f64)>, lookahead: f64, speed: f64) -> Self {
        Self {
            path,
            lookahead,
            speed,
            progress: 0,
        }
    }

    /// `(v_ref, ω_ref)` from the (measured) pose; `None` at the end.
    pub fn command(&mut self, x: f64, y: f64, theta: f64) -> Option<(f64, f64)> {
        // advance the closest point monotonically
        let window = (self.progress + 200).min(self.path.len());
        let mut best = self.progress;
        let mut best_d = f64::MAX;
        for (i, &(px, py)) in self
            .path
            .iter()
            .enumerate()
            .take(window)
            .skip(self.progress)
        {
            let d = (px - x).hypot(py - y);
            if d < best_d {
                best_d = d;
                best = i;
            }
        }
        self.progress = best;
        let end = *self.path.last()?;
        let to_end = (end.0 - x).hypot(end.1 - y);
        if to_end < 0.05 || (self.progress + 1 >= self.path.len() && to_end < 0.3) {
            return None;
        }
        let goal = self.path[self.progress..]
            .iter()
            .find(|&&(px, py)| (px - x).hypot(py - y) >= self.lookahead)
            .copied()
            .unwrap_or(end);
        let (dx, dy) = (goal.0 - x, goal.1 - y);
        let alpha = dy.atan2(dx) - theta;
        let alpha = alpha.sin().atan2(alpha.cos());
        let dist = dx.hypot(dy).max(1e-6);
        let v = self.speed * to_end.clamp(0.15, 1.0);
        Some((v, 2.0 * v * alpha.sin() / dist))
    }

    /// Distance from `(x, y)` to the path (m).
    #[must_use]
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.path
            .iter()
            .map(|&(px, py)| (px - x).hypot(py - y))
            .fold(f64::MAX, f64::min)
    }
}
