//! What the tracks stand on.

use std::vec::Vec;

use super::random::Rng;

/// Which track.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The left track (positive body `y`).
    Left,
    /// The right track.
    Right,
}

/// Ground under a point of a track.
pub trait Ground {
    /// Friction coefficient `μ` under `side` at world point `(x, y)` (m).
    fn friction(&self, side: Side, x: f64, y: f64) -> f64;
    /// Extra rolling-resistance coefficient there (obstacles to climb).
    fn resistance(&self, _side: Side, _x: f64, _y: f64) -> f64 {
        0.0
    }
}

/// The same friction everywhere (the paper's Case A, and Section 4.2's
/// case 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformGround {
    /// `μ`.
    pub friction: f64,
}

impl Ground for UniformGround {
    fn friction(&self, _: Side, _: f64, _: f64) -> f64 {
        self.friction
    }
}

/// A different friction under each side (Section 4.2's case 2: 0.7 left,
/// 0.08 right).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitGround {
    /// `μ` under the left track.
    pub left: f64,
    /// `μ` under the right track.
    pub right: f64,
}

impl Ground for SplitGround {
    fn friction(&self, side: Side, _: f64, _: f64) -> f64 {
        match side {
            Side::Left => self.left,
            Side::Right => self.right,
        }
    }
}

/// A disc of ground that differs from its surroundings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    /// Centre (m).
    pub x: f64,
    /// Centre (m).
    pub y: f64,
    /// Radius (m).
    pub radius: f64,
    /// Friction inside (replaces the base), if it changes it.
    pub friction: Option<f64>,
    /// Extra rolling resistance inside.
    pub resistance: f64,
}

/// Uniform ground with patches: loose obstacles (lower, patchy friction) or
/// fixed ones (short resistance bumps).
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleGround {
    /// `μ` outside the patches.
    pub base: f64,
    /// The patches.
    pub patches: Vec<Patch>,
}

impl ObstacleGround {
    /// Case B of Section 5.1: loose obstacles under one track only. Along
    /// `path` (points in m), `count` discs of radius 6 cm on the line of the
    /// right track (`offset` m to the right of the path), each making the
    /// ground slippery (`μ` = `slippery`) where it lies.
    #[must_use]
    pub fn loose_one_side(
        base: f64,
        slippery: f64,
        path: &[(f64, f64)],
        offset: f64,
        count: usize,
        seed: u64,
    ) -> Self {
        let mut rng = Rng::new(seed);
        let patches = (0..count)
            .map(|_| {
                let (x, y, nx, ny) = point_on(path, rng.range(0.1, 0.9));
                Patch {
                    x: x + nx * offset,
                    y: y + ny * offset,
                    radius: 0.06,
                    friction: Some(slippery),
                    resistance: 0.0,
                }
            })
            .collect();
        Self { base, patches }
    }

    /// Case C of Section 5.1: fixed small obstacles under both tracks:
    /// `count` bumps of radius 3 cm on each track's line, each adding
    /// `resistance` to the rolling resistance while a track crosses it.
    #[must_use]
    pub fn fixed_both_sides(
        base: f64,
        resistance: f64,
        path: &[(f64, f64)],
        offset: f64,
        count: usize,
        seed: u64,
    ) -> Self {
        let mut rng = Rng::new(seed);
        let mut patches = Vec::new();
        for _ in 0..count {
            let (x, y, nx, ny) = point_on(path, rng.range(0.05, 0.95));
            for side in [1.0, -1.0] {
                patches.push(Patch {
                    x: x + side * nx * offset,
                    y: y + side * ny * offset,
                    radius: 0.03,
                    friction: None,
                    resistance,
                });
            }
        }
        Self { base, patches }
    }
}

impl Ground for ObstacleGround {
    fn friction(&self, _: Side, x: f64, y: f64) -> f64 {
        self.patches
            .iter()
            .filter(|p| (p.x - x).hypot(p.y - y) <= p.radius)
            .find_map(|p| p.friction)
            .unwrap_or(self.base)
    }

    fn resistance(&self, _: Side, x: f64, y: f64) -> f64 {
        self.patches
            .iter()
            .filter(|p| (p.x - x).hypot(p.y - y) <= p.radius)
            .map(|p| p.resistance)
            .sum()
    }
}

/// The point at `fraction` of the polyline's length, with the unit normal
/// to its right `(nx, ny)`.
fn point_on(path: &[(f64, f64)], fraction: f64) -> (f64, f64, f64, f64) {
    let total: f64 = path
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    let mut left = fraction * total;
    for w in path.windows(2) {
        let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        if left <= len && len > 0.0 {
            let (tx, ty) = ((w[1].0 - w[0].0) / len, (w[1].1 - w[0].1) / len);
            return (w[0].0 + tx * left, w[0].1 + ty * left, ty, -tx);
        }
        left -= len;
    }
    let (x, y) = path.last().copied().unwrap_or((0.0, 0.0));
    (x, y, 0.0, -1.0)
}
