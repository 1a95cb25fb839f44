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
    /// Both at once, `(friction, resistance)`: what the vehicle asks at
    /// every contact point of every integration stage, so a ground whose
    /// two answers share a search answers them in one.
    fn sample(&self, side: Side, x: f64, y: f64) -> (f64, f64) {
        (self.friction(side, x, y), self.resistance(side, x, y))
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
    fn friction(&self, side: Side, x: f64, y: f64) -> f64 {
        self.sample(side, x, y).0
    }

    fn resistance(&self, side: Side, x: f64, y: f64) -> f64 {
        self.sample(side, x, y).1
    }

    fn sample(&self, _: Side, x: f64, y: f64) -> (f64, f64) {
        let (mut friction, mut resistance) = (None, 0.0);
        for p in self.patches.iter().filter(|p| p.contains(x, y)) {
            friction = friction.or(p.friction);
            resistance += p.resistance;
        }
        (friction.unwrap_or(self.base), resistance)
    }
}

impl Patch {
    /// Whether `(x, y)` lies in the disc. The square around it is tested
    /// first: most points are far from most patches, and `hypot` costs
    /// tens of times more than a comparison; a point outside the square has a
    /// `hypot` above the radius anyway (it is at least the larger of
    /// `|dx|`, `|dy|`), so the answer is the same.
    #[must_use]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (self.x - x, self.y - y);
        dx.abs() <= self.radius && dy.abs() <= self.radius && dx.hypot(dy) <= self.radius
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

/// An [`ObstacleGround`] with its patches filed by the cells of a square
/// grid, so that a point is tested only against the patches whose
/// bounding squares touch its cell. The vehicle asks for the ground at six
/// contact points in each of the four stages of every integration step,
/// and testing each against every patch of a protocol's ground would take
/// most of the simulator's time. The answers are those of the ground
/// itself: a patch left out of a point's cell has the point outside its square, so
/// outside its disc, and the patches of a cell are tested in the ground's
/// order, so the first friction found and the sum of resistances are the
/// same.
#[derive(Debug, Clone)]
pub(crate) struct IndexedObstacles {
    ground: ObstacleGround,
    /// `None` when a patch has a coordinate or radius that is not finite:
    /// every patch is tested then, as the ground does.
    grid: Option<Grid>,
}

/// The cells of [`IndexedObstacles`], row by row.
#[derive(Debug, Clone)]
struct Grid {
    /// Lower-left corner of cell `(0, 0)` (m).
    origin: (f64, f64),
    /// Cells per metre, the inverse of a cell's side.
    per_cell: f64,
    /// Cells in a row.
    columns: usize,
    /// Cells in a row and in a column, as the cell coordinates are
    /// compared with them.
    extent: (f64, f64),
    /// The patches of cell `c` are `entries[cells[c].0..cells[c].1]`,
    /// copies of the ground's in its order: a point's few candidates
    /// are read in one place.
    cells: Vec<(u32, u32)>,
    entries: Vec<Patch>,
}

/// How far, in cells, a patch's square is widened before it is filed:
/// far more than the rounding of a point's cell coordinate, far less than
/// a cell.
const FILING_MARGIN: f64 = 1e-6;

impl IndexedObstacles {
    /// Files the patches of `ground`.
    pub(crate) fn new(ground: ObstacleGround) -> Self {
        let grid = Grid::new(&ground.patches);
        Self { ground, grid }
    }
}

impl Grid {
    fn new(patches: &[Patch]) -> Option<Self> {
        if patches.is_empty()
            || !patches
                .iter()
                .all(|p| p.x.is_finite() && p.y.is_finite() && p.radius.is_finite())
        {
            return None;
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut largest: f64 = 0.0;
        for p in patches {
            let r = p.radius.max(0.0);
            x0 = x0.min(p.x - r);
            x1 = x1.max(p.x + r);
            y0 = y0.min(p.y - r);
            y1 = y1.max(p.y + r);
            largest = largest.max(r);
        }
        // cells the size of the largest patch, but at most about 512 a
        // side however far apart the patches lie
        let extent = (x1 - x0).max(y1 - y0);
        let cell = (2.0 * largest).max(extent / 512.0);
        if !(cell.is_finite() && cell > 0.0) {
            return None;
        }
        // a cell of margin all round, so that every patch lies inside
        let origin = (x0 - cell, y0 - cell);
        let columns = ((x1 - origin.0) / cell).ceil() as usize + 2;
        let rows = ((y1 - origin.1) / cell).ceil() as usize + 2;
        let span = |centre: f64, r: f64, start: f64, count: usize| {
            let lo = ((centre - r - start) / cell - FILING_MARGIN)
                .floor()
                .max(0.0) as usize;
            let hi = ((centre + r - start) / cell + FILING_MARGIN)
                .floor()
                .max(0.0) as usize;
            lo..=hi.min(count - 1)
        };
        let mut cells: Vec<Vec<usize>> = std::vec![Vec::new(); columns * rows];
        for (i, p) in patches.iter().enumerate() {
            let r = p.radius.max(0.0);
            for row in span(p.y, r, origin.1, rows) {
                for column in span(p.x, r, origin.0, columns) {
                    cells[row * columns + column].push(i);
                }
            }
        }
        let mut entries = Vec::new();
        let mut ranges = Vec::with_capacity(cells.len());
        for c in cells {
            let start = u32::try_from(entries.len()).ok()?;
            entries.extend(c.into_iter().map(|i| patches[i]));
            ranges.push((start, u32::try_from(entries.len()).ok()?));
        }
        Some(Self {
            origin,
            per_cell: 1.0 / cell,
            columns,
            extent: (columns as f64, rows as f64),
            cells: ranges,
            entries,
        })
    }

    /// The patches whose squares touch the cell of `(x, y)`; none for a
    /// point off the grid (or not finite), which no patch contains.
    fn near(&self, x: f64, y: f64) -> &[Patch] {
        // the cell's coordinates need not be exact: a point that rounding
        // puts just over a cell's edge is still in the squares filed
        // there, which are widened by the filing margin
        let column = (x - self.origin.0) * self.per_cell;
        let row = (y - self.origin.1) * self.per_cell;
        // also false for NaN
        if !(column >= 0.0 && row >= 0.0 && column < self.extent.0 && row < self.extent.1) {
            return &[];
        }
        // truncation is the floor here, the coordinates being positive
        let (start, end) = self.cells[row as usize * self.columns + column as usize];
        &self.entries[start as usize..end as usize]
    }
}

impl Ground for IndexedObstacles {
    fn friction(&self, side: Side, x: f64, y: f64) -> f64 {
        self.sample(side, x, y).0
    }

    fn resistance(&self, side: Side, x: f64, y: f64) -> f64 {
        self.sample(side, x, y).1
    }

    fn sample(&self, side: Side, x: f64, y: f64) -> (f64, f64) {
        let Some(grid) = &self.grid else {
            return self.ground.sample(side, x, y);
        };
        let (mut friction, mut resistance) = (None, 0.0);
        for p in grid.near(x, y) {
            if p.contains(x, y) {
                friction = friction.or(p.friction);
                resistance += p.resistance;
            }
        }
        (friction.unwrap_or(self.ground.base), resistance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index answers as the ground does, on a dense scan over and
    /// around the grounds of both lab cases and on points at the patches'
    /// rims, where a misfiled patch would show.
    #[test]
    fn the_index_answers_as_the_ground() {
        let path = super::super::path::rounded_l(1.5, 0.5);
        let mut grounds = std::vec::Vec::new();
        for seed in 1..=3 {
            grounds.push(ObstacleGround::loose_one_side(
                0.6, 0.15, &path, 0.29, 12, seed,
            ));
            grounds.push(ObstacleGround::fixed_both_sides(
                0.6, 0.25, &path, 0.29, 12, seed,
            ));
        }
        // overlapping patches: the first friction and the summed resistance
        let mut overlap = grounds[1].clone();
        let first = overlap.patches[0];
        overlap.patches.push(Patch {
            friction: Some(0.3),
            resistance: 0.5,
            radius: 0.05,
            ..first
        });
        grounds.push(overlap);
        for ground in grounds {
            let indexed = IndexedObstacles::new(ground.clone());
            assert!(indexed.grid.is_some());
            let mut points = std::vec::Vec::new();
            for i in 0..=600 {
                for j in 0..=600 {
                    points.push((
                        -0.5 + 3.0 * f64::from(i) / 600.0,
                        -0.5 + 3.0 * f64::from(j) / 600.0,
                    ));
                }
            }
            for p in &ground.patches {
                for k in 0..64 {
                    let a = core::f64::consts::TAU * f64::from(k) / 64.0;
                    for r in [p.radius, p.radius * (1.0 - 1e-15), p.radius * (1.0 + 1e-15)] {
                        points.push((p.x + r * a.cos(), p.y + r * a.sin()));
                    }
                }
            }
            points.extend([(f64::NAN, 0.0), (0.0, f64::INFINITY), (-1e9, 1e9)]);
            for (x, y) in points {
                for side in [Side::Left, Side::Right] {
                    let (a, b) = (ground.sample(side, x, y), indexed.sample(side, x, y));
                    assert_eq!(a.0.to_bits(), b.0.to_bits(), "friction at {x}, {y}");
                    assert_eq!(a.1.to_bits(), b.1.to_bits(), "resistance at {x}, {y}");
                }
            }
        }
    }
}
