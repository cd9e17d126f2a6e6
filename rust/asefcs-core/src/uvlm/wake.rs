//! The shed wake of one lifting surface (Katz & Plotkin §13.12).
//!
//! Point row 0 is the current shedding line (the back segments of the trailing-edge rings); ring
//! row k lies between point rows k and k + 1. Each step every wake point is convected (with the
//! free stream, or with the local velocity for a free wake), the rows move down by one, the new
//! shedding line becomes row 0 and the new first ring takes the trailing-edge circulation of the
//! previous step: the discrete Kutta condition of K&P. The oldest row leaves the wake when it is
//! full. Buffers are sized once for the full wake.

use super::biot_savart::{Segments, Soa3};
use super::grid_kernel::Sheet;
use super::Compressibility;

#[derive(Debug)]
pub(crate) struct Wake {
    pub n_s: usize,
    pub max_rows: usize,
    /// Ring rows in the wake now (point rows: `rows + 1`).
    pub rows: usize,
    /// (max_rows + 1) x (n_s + 1) points.
    pub points: Vec<[f64; 3]>,
    /// max_rows x n_s ring strengths.
    pub gamma: Vec<f64>,
}

clone_by_fields!(Wake { n_s, max_rows, rows, points, gamma });

impl Wake {
    pub fn new(n_s: usize, max_rows: usize, shedding_line: &[[f64; 3]]) -> Self {
        let mut points = vec![[0.0; 3]; (max_rows + 1) * (n_s + 1)];
        points[..=n_s].copy_from_slice(shedding_line);
        Wake { n_s, max_rows, rows: 0, points, gamma: vec![0.0; max_rows * n_s] }
    }

    /// Place the shedding line at row 0 without shedding (the start of a run).
    pub fn set_shedding_line(&mut self, shedding_line: &[[f64; 3]]) {
        self.points[..=self.n_s].copy_from_slice(shedding_line);
    }

    pub fn n_active_points(&self) -> usize {
        (self.rows + 1) * (self.n_s + 1)
    }

    /// Move every active point by `dt` times its velocity (`vel(k)` for point k).
    pub fn convect(&mut self, dt: f64, vel: impl Fn(usize) -> [f64; 3]) {
        let n = self.n_active_points();
        for (k, p) in self.points[..n].iter_mut().enumerate() {
            let v = vel(k);
            *p = [0, 1, 2].map(|i| p[i] + dt * v[i]);
        }
    }

    /// Shift the rows down, put the new shedding line at row 0 and shed `gamma_te` into ring row 0.
    pub fn shed(&mut self, shedding_line: &[[f64; 3]], gamma_te: &[f64]) {
        let w = self.n_s + 1;
        let keep_points = (self.rows + 1).min(self.max_rows);
        self.points.copy_within(0..keep_points * w, w);
        self.points[..w].copy_from_slice(shedding_line);
        let keep_rings = self.rows.min(self.max_rows - 1);
        self.gamma.copy_within(0..keep_rings * self.n_s, self.n_s);
        self.gamma[..self.n_s].copy_from_slice(gamma_te);
        self.rows = (self.rows + 1).min(self.max_rows);
    }

    /// Fill the whole wake as a steady one: straight rows `step` apart, strengths `gamma_te`.
    pub fn fill_steady(&mut self, shedding_line: &[[f64; 3]], step: [f64; 3], gamma_te: &[f64]) {
        let w = self.n_s + 1;
        for (r, row) in self.points.chunks_mut(w).enumerate() {
            for (p, q) in row.iter_mut().zip(shedding_line) {
                *p = [0, 1, 2].map(|i| q[i] + r as f64 * step[i]);
            }
        }
        for r in 0..self.max_rows {
            self.gamma[r * self.n_s..(r + 1) * self.n_s].copy_from_slice(gamma_te);
        }
        self.rows = self.max_rows;
    }

    /// Append the wake rings as unique segments of net strength (Prandtl–Glauert coordinates).
    pub fn push_segments(&self, comp: &Compressibility, segs: &mut Segments) {
        if self.rows == 0 {
            return;
        }
        let w = self.n_s + 1;
        let g = |r: usize, j: usize| {
            if r < self.rows {
                self.gamma[r * self.n_s + j]
            } else {
                0.0
            }
        };
        let p = |r: usize, j: usize| comp.stretch(self.points[r * w + j]);
        for r in 0..=self.rows {
            for j in 0..self.n_s {
                let up = if r > 0 { g(r - 1, j) } else { 0.0 };
                segs.push(p(r, j), p(r, j + 1), g(r, j) - up);
            }
        }
        for r in 0..self.rows {
            for j in 0..=self.n_s {
                let left = if j > 0 { g(r, j - 1) } else { 0.0 };
                let right = if j < self.n_s { g(r, j) } else { 0.0 };
                segs.push(p(r, j), p(r + 1, j), left - right);
            }
        }
    }

    /// The wake as a sheet of rings for [`grid_kernel`](super::grid_kernel), its active points
    /// written to `points` (Prandtl–Glauert coordinates). Point row 0 is the shedding line: right
    /// after a shed the segments off it ([`Part::AfterFirstRow`](super::grid_kernel::Part)) are set
    /// by the state before the step alone (their points were convected from it and their strengths
    /// are its trailing-edge circulations), whatever the new lattice.
    pub fn sheet<'a>(&'a self, comp: &Compressibility, points: &'a mut Soa3) -> Sheet<'a> {
        points.clear();
        self.push_points(comp, points);
        Sheet { points, rows: self.rows, cols: self.n_s, gamma: &self.gamma[..self.rows * self.n_s] }
    }

    /// Append the active points (Prandtl–Glauert coordinates) to `targets`.
    pub fn push_points(&self, comp: &Compressibility, targets: &mut Soa3) {
        for k in 0..self.n_active_points() {
            targets.push(comp.stretch(self.points[k]));
        }
    }
}

/// The velocity that a wake's old segments (those off the shedding line, [`Wake::sheet`])
/// induce at the collocation points, kept for the sub-iterations of one coupled step.
///
/// Every sub-iteration redoes the step from the same state at t_n with a new lattice, so the old
/// segments are the same each time and only the collocation points move: by the sub-iterations'
/// corrections, micrometres. Their velocity there is taken from the step's first evaluation when no
/// point has moved further than the tolerance from where it was then; the change it leaves out is
/// the old wake's velocity gradient times that distance. The old segments are nearly all of the
/// wake (all rows but one), and so nearly all of a step's Biot–Savart work. Only the first
/// evaluation for a state is kept, so that the step's result depends on that state and the lattices
/// of its sub-iterations alone (a replayed run repeats it bitwise).
#[derive(Debug, Default)]
pub(crate) struct OldWakeVelocity {
    /// The solver state the kept velocity belongs to (0: none) and the points it was computed at.
    stamp: u64,
    targets: Soa3,
    vel: Soa3,
    /// A later evaluation for the same state, not kept.
    scratch: Soa3,
    /// Evaluations taken from the kept velocity so far.
    pub reuses: usize,
}

clone_by_fields!(OldWakeVelocity { stamp, targets, vel, scratch, reuses });

impl OldWakeVelocity {
    pub fn with_capacity(n: usize) -> Self {
        OldWakeVelocity {
            stamp: 0,
            targets: Soa3::with_capacity(n),
            vel: Soa3::with_capacity(n),
            scratch: Soa3::with_capacity(n),
            reuses: 0,
        }
    }

    /// Whether the kept velocity was computed for the state `stamp` at points within `tolerance`
    /// (metres, each point) of `targets`.
    pub fn holds_for(&self, stamp: u64, targets: &Soa3, tolerance: f64) -> bool {
        self.stamp == stamp
            && self.targets.len() == targets.len()
            && (0..targets.len()).all(|i| {
                let (p, q) = (self.targets.get(i), targets.get(i));
                (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>() <= tolerance * tolerance
            })
    }

    /// The kept velocity (after [`Self::holds_for`]).
    pub fn reuse(&mut self) -> &Soa3 {
        self.reuses += 1;
        &self.vel
    }

    /// The velocity at `targets` that `compute` adds to a zeroed buffer (the old segments'), kept
    /// when it is the first for the state `stamp`.
    pub fn evaluate(&mut self, stamp: u64, targets: &Soa3, compute: impl FnOnce(&mut Soa3)) -> &Soa3 {
        let first = self.stamp != stamp;
        let out = if first { &mut self.vel } else { &mut self.scratch };
        out.reset(targets.len());
        compute(out);
        if first {
            self.targets.clone_from(targets);
            self.stamp = stamp;
            &self.vel
        } else {
            &self.scratch
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shedding_shifts_rows_and_truncates_the_oldest() {
        let line = |x: f64| [[x, 0.0, 0.0], [x, 1.0, 0.0]];
        let mut w = Wake::new(1, 2, &line(0.0));
        for step in 1..=4 {
            w.convect(1.0, |_| [1.0, 0.0, 0.0]);
            w.shed(&line(0.0), &[step as f64]);
        }
        assert_eq!(w.rows, 2);
        assert_eq!(w.gamma, vec![4.0, 3.0]);
        let xs: Vec<f64> = w.points.iter().step_by(2).map(|p| p[0]).collect();
        assert_eq!(xs, vec![0.0, 1.0, 2.0]);
        let mut s = Segments::default();
        w.push_segments(&Compressibility::new([1.0, 0.0, 0.0], 0.0), &mut s);
        // Spanwise: rows 0, 1, 2 (net 4, -1, -3); chordwise: 2 rows x 2 columns.
        assert_eq!(s.len(), 7);
    }
}
