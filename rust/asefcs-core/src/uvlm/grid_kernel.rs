//! The Biot–Savart law ([`super::biot_savart`]) over a structured sheet of vortex rings: a wake.
//!
//! A sheet of `rows` x `cols` rings on a grid of (rows + 1) x (cols + 1) points, ring (r, j) with
//! corners (r, j), (r, j + 1), (r + 1, j + 1), (r + 1, j) and strength Γ_rj, is the same as its
//! unique segments of net strength: spanwise (r, j) → (r, j + 1) with Γ_rj − Γ_(r−1)j and chordwise
//! (r, j) → (r + 1, j) with Γ_r(j−1) − Γ_rj (Γ = 0 outside the sheet). Each segment's law needs the
//! distances |P − A| and |P − B| of the target P from its end points; every point is the end of up
//! to four segments, so the sweep below computes P − X and |P − X| once per grid point and target,
//! a row of points at a time, and each segment takes them from there: one square root per point
//! instead of two per segment, and the one division of each segment. Blocks of targets run on
//! rayon's threads when the work is large; nothing is allocated (the row buffers are on the stack).

use super::biot_savart::Soa3;
use rayon::prelude::*;

const FOUR_PI_INV: f64 = 0.25 / std::f64::consts::PI;
/// As in the segment kernel: a target on a segment's end point gives 0, not NaN.
const TINY: f64 = 1e-200;
/// Targets per block (two AVX2 vectors), grid columns per pass of the row sweep, and blocks per
/// rayon task (they share the task's row buffers).
const BT: usize = 8;
const CH: usize = 32;
const TASK: usize = 8;
/// Below this many segment evaluations the work stays on the calling thread.
const PARALLEL_MIN: usize = 1 << 16;

/// Which of a sheet's segments: all, those on or from point row 0 (the spanwise segments of row 0
/// and the chordwise sides of ring row 0: a wake's newest row), or all the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    All,
    FirstRow,
    AfterFirstRow,
}

/// A sheet of vortex rings on a grid of points (row-major, (rows + 1) x (cols + 1), in the
/// coordinates of the law: Prandtl–Glauert for the UVLM) with ring strengths `gamma` (rows x cols).
#[derive(Debug, Clone, Copy)]
pub struct Sheet<'a> {
    pub points: &'a Soa3,
    pub rows: usize,
    pub cols: usize,
    pub gamma: &'a [f64],
}

impl Sheet<'_> {
    fn ring(&self, r: isize, j: isize) -> f64 {
        if r < 0 || j < 0 || r as usize >= self.rows || j as usize >= self.cols {
            0.0
        } else {
            self.gamma[r as usize * self.cols + j as usize]
        }
    }
    fn spanwise(&self, r: usize, j: usize) -> f64 {
        let (r, j) = (r as isize, j as isize);
        self.ring(r, j) - self.ring(r - 1, j)
    }
    fn chordwise(&self, r: usize, j: usize) -> f64 {
        let (r, j) = (r as isize, j as isize);
        self.ring(r, j - 1) - self.ring(r, j)
    }
    fn point(&self, r: usize, j: usize) -> [f64; 3] {
        self.points.get(r * (self.cols + 1) + j)
    }
    /// (spanwise point rows, chordwise ring rows) of `part`, as inclusive-exclusive ranges.
    fn ranges(&self, part: Part) -> ((usize, usize), (usize, usize)) {
        match part {
            Part::All => ((0, self.rows + 1), (0, self.rows)),
            Part::FirstRow => ((0, 1), (0, self.rows.min(1))),
            Part::AfterFirstRow => ((1, self.rows + 1), (1, self.rows)),
        }
    }
    fn n_segments(&self, part: Part) -> usize {
        let ((s0, s1), (c0, c1)) = self.ranges(part);
        (s1 - s0) * self.cols + c1.saturating_sub(c0) * (self.cols + 1)
    }
}

/// P − X and |P − X| of one row of grid points (a pass of up to `CH + 1` columns) for a block of targets.
struct Row {
    d: [[[f64; BT]; 3]; CH + 1],
    q: [[f64; BT]; CH + 1],
}

impl Row {
    fn new() -> Self {
        Row { d: [[[0.0; BT]; 3]; CH + 1], q: [[0.0; BT]; CH + 1] }
    }

    /// Row `r`'s points from column `j0` to `j1` against the targets `p` (x, y, z lanes).
    #[inline(always)]
    fn fill(&mut self, sheet: &Sheet, r: usize, j0: usize, j1: usize, p: &[[f64; BT]; 3]) {
        for (k, j) in (j0..=j1).enumerate() {
            let x = sheet.point(r, j);
            let (d, q) = (&mut self.d[k], &mut self.q[k]);
            for t in 0..BT {
                d[0][t] = p[0][t] - x[0];
                d[1][t] = p[1][t] - x[1];
                d[2][t] = p[2][t] - x[2];
                q[t] = (d[0][t] * d[0][t] + d[1][t] * d[1][t] + d[2][t] * d[2][t] + TINY).sqrt();
            }
        }
    }
}

/// Add the velocity of the segment from grid point `a` (its row `ra`, column `ka` of the pass) to
/// `b`, of strength Γ/4π `g` and core term δ²|r₀|² `core`, at the block's targets (K&P §10.4.5).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn segment(ra: &Row, ka: usize, rb: &Row, kb: usize, r0: [f64; 3], g: f64, core: f64, v: &mut [[f64; BT]; 3]) {
    let (d1, q1, d2, q2) = (&ra.d[ka], &ra.q[ka], &rb.d[kb], &rb.q[kb]);
    for t in 0..BT {
        let (r1x, r1y, r1z) = (d1[0][t], d1[1][t], d1[2][t]);
        let (r2x, r2y, r2z) = (d2[0][t], d2[1][t], d2[2][t]);
        let cx = r1y * r2z - r1z * r2y;
        let cy = r1z * r2x - r1x * r2z;
        let cz = r1x * r2y - r1y * r2x;
        let c2 = cx * cx + cy * cy + cz * cz;
        let e1 = r0[0] * r1x + r0[1] * r1y + r0[2] * r1z;
        let e2 = r0[0] * r2x + r0[1] * r2y + r0[2] * r2z;
        let f = g * (e1 * q2[t] - e2 * q1[t]) / (q1[t] * q2[t] * (c2 + core + TINY));
        v[0][t] += f * cx;
        v[1][t] += f * cy;
        v[2][t] += f * cz;
    }
}

/// The velocity of `part` of `sheet` at one block of up to `BT` targets (`p`), added to `out`;
/// `rows` are work buffers.
#[inline(always)]
fn block_generic(sheet: &Sheet, part: Part, delta2: f64, p: [&[f64]; 3], out: [&mut [f64]; 3], rows: &mut [Row; 2]) {
    let n = p[0].len();
    let mut pt = [[0.0; BT]; 3];
    for c in 0..3 {
        pt[c][..n].copy_from_slice(&p[c][..n]);
        // Padding targets sit far away (their results are dropped); a finite distance keeps the
        // lanes free of NaN.
        pt[c][n..].fill(1e6);
    }
    let ((s0, s1), (c0, c1)) = sheet.ranges(part);
    let (first, last) = (s0.min(c0), (s1 - 1).max(c1));
    let mut v = [[0.0; BT]; 3];
    let [row_a, row_b] = rows;
    // Swapped as references at each row: the rows themselves stay where they are.
    let (mut cur, mut next) = (row_a, row_b);
    let mut j0 = 0;
    loop {
        let j1 = (j0 + CH).min(sheet.cols);
        let chord_end = if j1 == sheet.cols { j1 + 1 } else { j1 };
        cur.fill(sheet, first, j0, j1, &pt);
        for r in first..=last {
            if (s0..s1).contains(&r) {
                for j in j0..j1 {
                    let g = sheet.spanwise(r, j);
                    if g != 0.0 {
                        let (a, b) = (sheet.point(r, j), sheet.point(r, j + 1));
                        let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                        let core = delta2 * (r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2]);
                        segment(cur, j - j0, cur, j + 1 - j0, r0, g * FOUR_PI_INV, core, &mut v);
                    }
                }
            }
            if r == last {
                break;
            }
            next.fill(sheet, r + 1, j0, j1, &pt);
            if (c0..c1).contains(&r) {
                for j in j0..chord_end {
                    let g = sheet.chordwise(r, j);
                    if g != 0.0 {
                        let (a, b) = (sheet.point(r, j), sheet.point(r + 1, j));
                        let r0 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                        let core = delta2 * (r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2]);
                        segment(cur, j - j0, next, j - j0, r0, g * FOUR_PI_INV, core, &mut v);
                    }
                }
            }
            std::mem::swap(&mut cur, &mut next);
        }
        if j1 == sheet.cols {
            break;
        }
        j0 = j1;
    }
    for (c, o) in out.into_iter().enumerate() {
        o.iter_mut().zip(&v[c]).for_each(|(a, b)| *a += b);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn block_avx2(sheet: &Sheet, part: Part, delta2: f64, p: [&[f64]; 3], out: [&mut [f64]; 3], rows: &mut [Row; 2]) {
    block_generic(sheet, part, delta2, p, out, rows)
}

fn block(sheet: &Sheet, part: Part, delta2: f64, p: [&[f64]; 3], out: [&mut [f64]; 3], rows: &mut [Row; 2]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU was just checked to support AVX2 and FMA, the only requirement of
            // `block_avx2`'s target features; the function itself is safe code.
            unsafe { block_avx2(sheet, part, delta2, p, out, rows) };
            return;
        }
    }
    block_generic(sheet, part, delta2, p, out, rows)
}

/// Add to `vel` the velocity that `part` of `sheet` induces at `targets` (core radius `delta`, m):
/// the same as the segment kernel on the sheet's unique segments of net strength.
pub fn sheet_velocity(sheet: &Sheet, part: Part, delta: f64, targets: &Soa3, vel: &mut Soa3) {
    let n = targets.len();
    debug_assert_eq!(vel.len(), n);
    debug_assert_eq!(sheet.points.len(), (sheet.rows + 1) * (sheet.cols + 1));
    if n == 0 || sheet.rows == 0 || sheet.cols == 0 {
        return;
    }
    let delta2 = delta * delta;
    // One task: the blocks of targets from `start`, into `vx`, `vy`, `vz`, with one pair of row buffers.
    let run = |start: usize, vx: &mut [f64], vy: &mut [f64], vz: &mut [f64]| {
        let mut rows = [Row::new(), Row::new()];
        for (b, ((x, y), z)) in vx.chunks_mut(BT).zip(vy.chunks_mut(BT)).zip(vz.chunks_mut(BT)).enumerate() {
            let r = start + b * BT..start + b * BT + x.len();
            block(sheet, part, delta2, [&targets.x[r.clone()], &targets.y[r.clone()], &targets.z[r]], [x, y, z], &mut rows);
        }
    };
    if n * sheet.n_segments(part) < PARALLEL_MIN {
        run(0, &mut vel.x, &mut vel.y, &mut vel.z);
        return;
    }
    let task = TASK * BT;
    vel.x
        .par_chunks_mut(task)
        .zip(vel.y.par_chunks_mut(task))
        .zip(vel.z.par_chunks_mut(task))
        .enumerate()
        .for_each(|(c, ((vx, vy), vz))| run(c * task, vx, vy, vz));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uvlm::biot_savart::{induced_velocity, Segments};

    /// A wavy sheet of `rows` x `cols` rings with some strengths zero, its unique segments, targets.
    fn case(rows: usize, cols: usize) -> (Soa3, Vec<f64>, Segments, Soa3) {
        let mut points = Soa3::default();
        for r in 0..=rows {
            for j in 0..=cols {
                let (x, y) = (0.3 * r as f64 + 0.02 * j as f64, 0.25 * j as f64);
                points.push([x, y, 0.05 * (0.7 * x + 1.3 * y).sin()]);
            }
        }
        let gamma: Vec<f64> = (0..rows * cols).map(|k| if k % 7 == 3 { 0.0 } else { 1.0 + 0.1 * (k as f64).cos() }).collect();
        let sheet = Sheet { points: &points, rows, cols, gamma: &gamma };
        let mut segs = Segments::default();
        for r in 0..=rows {
            for j in 0..cols {
                segs.push(sheet.point(r, j), sheet.point(r, j + 1), sheet.spanwise(r, j));
            }
        }
        for r in 0..rows {
            for j in 0..=cols {
                segs.push(sheet.point(r, j), sheet.point(r + 1, j), sheet.chordwise(r, j));
            }
        }
        let mut targets = Soa3::default();
        for k in 0..37 {
            let k = k as f64;
            targets.push([-1.0 + 0.11 * k, 0.13 * k - 0.5, 0.2 * (0.4 * k).cos()]);
        }
        targets.push(points.get(points.len() / 2)); // a target on a grid point
        (points, gamma, segs, targets)
    }

    fn velocity(sheet: &Sheet, part: Part, targets: &Soa3) -> Soa3 {
        let mut v = Soa3::default();
        v.reset(targets.len());
        sheet_velocity(sheet, part, 0.01, targets, &mut v);
        v
    }

    #[test]
    fn the_sweep_equals_the_segment_kernel_and_its_parts_add_up() {
        for (rows, cols) in [(0, 3), (1, 1), (3, 5), (6, 40), (2, 64)] {
            let (points, gamma, segs, targets) = case(rows, cols);
            let sheet = Sheet { points: &points, rows, cols, gamma: &gamma };
            let mut expected = Soa3::default();
            expected.reset(targets.len());
            induced_velocity(&segs, 0.01, &targets, &mut expected);
            let all = velocity(&sheet, Part::All, &targets);
            let (first, rest) = (velocity(&sheet, Part::FirstRow, &targets), velocity(&sheet, Part::AfterFirstRow, &targets));
            let scale = expected.x.iter().chain(&expected.y).chain(&expected.z).fold(1e-300f64, |m, v| m.max(v.abs()));
            for i in 0..targets.len() {
                let (e, a, f, r) = (expected.get(i), all.get(i), first.get(i), rest.get(i));
                for c in 0..3 {
                    assert!((a[c] - e[c]).abs() <= 1e-13 * scale, "{rows}x{cols} target {i}: {a:?} vs {e:?}");
                    assert!((f[c] + r[c] - e[c]).abs() <= 1e-13 * scale, "{rows}x{cols} target {i}: parts");
                    assert!(a[c].is_finite());
                }
            }
            if rows > 0 {
                assert!(first.x.iter().any(|v| *v != 0.0) && rest.x.iter().any(|v| *v != 0.0));
            }
        }
    }
}
