//! One linear block of the FCS in discrete time: out_k = C x_k + D in_k, x_{k+1} = A x_k + B in_k.
//!
//! Every row of the stacked [C D; A B] is a dot product with w = [x; in], summed left to right
//! (over j = 0, 1, …) as in the Python reference, so that runtime, generated code and reference
//! agree to the last bit. The runtime takes the products column by column instead of row by row:
//! acc_i += M_ij w_j for all rows i at once, j in increasing order. Each row still receives its
//! terms in the same order (the additions are exactly those of the row-wise sum), but the rows
//! are independent lanes, so one column is a handful of vector instructions (AVX2 where the CPU
//! has it, chosen at run time; no FMA, so the same bits). The block stores M by columns, each
//! padded with zero rows to a lane count from [`LANES`]; a padded row only accumulates zeros and
//! is never read.
//!
//! Like the Python reference, the runtime adds the products of the exact zeros too. Generated
//! code skips the structural zeros of a real Schur A (left of each row's start), which gives the
//! same number for finite w: the accumulator starts at +0 and, rounding to nearest, can never
//! become −0, so adding a product ±0 leaves it unchanged.

use crate::CoreError;

/// Row counts with an accumulator held in registers (one fixed-size loop each); blocks with more
/// rows accumulate in memory, at a few instructions more per column.
const LANES: [usize; 5] = [1, 2, 4, 8, 16];

/// The stacked [C D; A B] (o + n rows, n + i columns) column-major, each column padded to `lanes` rows.
#[derive(Debug, Clone, Default)]
struct Columns {
    lanes: usize,
    vals: Vec<f64>,
}

impl Columns {
    /// From row-major [C D] (o x (n + i)) over row-major [A B] (n x (n + i)).
    fn new(rows: usize, cols: usize, row_major: &[f64]) -> Self {
        let lanes = LANES.iter().copied().find(|&l| l >= rows).unwrap_or(rows);
        let mut vals = vec![0.0; lanes * cols];
        for i in 0..rows {
            for j in 0..cols {
                vals[j * lanes + i] = row_major[i * cols + j];
            }
        }
        Self { lanes, vals }
    }

    /// [out; x_next] = M [x; input], column by column (module docstring), into `buf` (`lanes`
    /// values, x read from `buf[x_at..]` before it is overwritten); `scratch` (`lanes` values) is
    /// workspace for blocks with more rows than a register accumulator holds.
    #[inline(never)]
    fn apply(&self, buf: &mut Vec<f64>, x_at: usize, n_x: usize, input: &[f64], scratch: &mut Vec<f64>) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU was just checked to support AVX2, the only requirement of
                // `apply_avx2`'s target feature; the function itself is safe code.
                unsafe { self.apply_avx2(buf, x_at, n_x, input, scratch) };
                return;
            }
        }
        self.apply_generic(buf, x_at, n_x, input, scratch);
    }

    /// [`Columns::apply`] compiled for AVX2: four lanes per instruction instead of two, the same
    /// multiplications and additions in the same order (no FMA), so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_avx2(&self, buf: &mut Vec<f64>, x_at: usize, n_x: usize, input: &[f64], scratch: &mut Vec<f64>) {
        self.apply_generic(buf, x_at, n_x, input, scratch);
    }

    #[inline(always)]
    fn apply_generic(&self, buf: &mut Vec<f64>, x_at: usize, n_x: usize, input: &[f64], scratch: &mut Vec<f64>) {
        match self.lanes {
            1 => self.apply_fixed::<1>(buf, x_at, n_x, input),
            2 => self.apply_fixed::<2>(buf, x_at, n_x, input),
            4 => self.apply_fixed::<4>(buf, x_at, n_x, input),
            8 => self.apply_fixed::<8>(buf, x_at, n_x, input),
            16 => self.apply_fixed::<16>(buf, x_at, n_x, input),
            _ => self.apply_any(buf, x_at, n_x, input, scratch),
        }
    }

    #[inline(always)]
    fn apply_fixed<const R: usize>(&self, buf: &mut [f64], x_at: usize, n_x: usize, input: &[f64]) {
        let (on_x, on_input) = self.vals.split_at(n_x * R);
        let mut acc = [0.0f64; R];
        add_columns(&mut acc, on_x, &buf[x_at..x_at + n_x]);
        add_columns(&mut acc, on_input, input);
        let buf: &mut [f64; R] = buf.try_into().expect("a buffer of R lanes");
        *buf = acc;
    }

    /// The same sums with the accumulator in memory (any number of rows).
    fn apply_any(&self, buf: &mut Vec<f64>, x_at: usize, n_x: usize, input: &[f64], scratch: &mut Vec<f64>) {
        scratch.iter_mut().for_each(|o| *o = 0.0);
        for (col, &wj) in self.vals.chunks_exact(self.lanes).zip(buf[x_at..x_at + n_x].iter().chain(input)) {
            for (o, m) in scratch.iter_mut().zip(col) {
                *o += m * wj;
            }
        }
        std::mem::swap(buf, scratch);
    }
}

/// acc_i += col_j[i] w_j for each column j in turn (R lanes).
#[inline(always)]
fn add_columns<const R: usize>(acc: &mut [f64; R], cols: &[f64], w: &[f64]) {
    for (col, &wj) in cols.chunks_exact(R).zip(w) {
        let col: &[f64; R] = col.try_into().expect("columns of R lanes");
        for i in 0..R {
            acc[i] += col[i] * wj;
        }
    }
}

/// Row-major [P Q] (P: rows x n, Q: rows x m) as one rows x (n + m) matrix.
fn side_by_side(rows: usize, n: usize, p: &[f64], m: usize, q: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows * (n + m));
    for i in 0..rows {
        out.extend_from_slice(&p[i * n..(i + 1) * n]);
        out.extend_from_slice(&q[i * m..(i + 1) * m]);
    }
    out
}

/// A discrete linear block with its state (docs/fcs.md: output first, then the state update).
///
/// The block keeps its output and its state in one buffer [out; x; padding] of the lane count of
/// its matrix, so that a step ends with one store of the accumulator and no copies.
#[derive(Debug, Clone)]
pub struct LinearBlock {
    n_x: usize,
    n_in: usize,
    n_out: usize,
    /// [C D; A B] acting on w = [x; in].
    m: Columns,
    /// D row-major when the block is a gain (no states), else empty.
    gain: Vec<f64>,
    /// [out; x; padding].
    buf: Vec<f64>,
    /// Workspace of blocks too large for a register accumulator.
    scratch: Vec<f64>,
}

/// The matrices of a block, row-major, as they come from the design (`DiscreteFcs` in Python).
#[derive(Debug, Clone, Default)]
pub struct BlockMatrices {
    pub n_states: usize,
    pub n_inputs: usize,
    pub n_outputs: usize,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub d: Vec<f64>,
}

impl BlockMatrices {
    /// A static gain `D` (`n_outputs` x `n_inputs`, row-major).
    pub fn gain(n_outputs: usize, n_inputs: usize, d: Vec<f64>) -> Self {
        Self { n_states: 0, n_inputs, n_outputs, a: vec![], b: vec![], c: vec![], d }
    }
}

impl LinearBlock {
    /// Check the sizes and finiteness of `m`; `what` names the block in errors.
    pub fn new(what: &'static str, m: &BlockMatrices) -> Result<Self, CoreError> {
        let (n, i, o) = (m.n_states, m.n_inputs, m.n_outputs);
        for (name, data, len) in [("A", &m.a, n * n), ("B", &m.b, n * i), ("C", &m.c, o * n), ("D", &m.d, o * i)] {
            if data.len() != len {
                return Err(CoreError::Shape {
                    what,
                    expected: format!("{name} with {len} entries"),
                    got: format!("{} entries", data.len()),
                });
            }
            if data.iter().any(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite { what });
            }
        }
        let mut stacked = side_by_side(o, n, &m.c, i, &m.d);
        stacked.extend(side_by_side(n, n, &m.a, i, &m.b));
        let gain = if n == 0 { m.d.clone() } else { vec![] };
        let columns = Columns::new(o + n, n + i, &stacked);
        let lanes = columns.lanes;
        let scratch = if LANES.contains(&lanes) { vec![] } else { vec![0.0; lanes] };
        Ok(Self { n_x: n, n_in: i, n_out: o, m: columns, gain, buf: vec![0.0; lanes], scratch })
    }

    pub fn n_states(&self) -> usize {
        self.n_x
    }
    pub fn n_inputs(&self) -> usize {
        self.n_in
    }
    pub fn n_outputs(&self) -> usize {
        self.n_out
    }

    /// out = C x + D input, then x <- A x + B input; the output is then [`LinearBlock::output`].
    /// Inlined, so that a gain costs its few products and no call.
    #[inline(always)]
    pub fn step(&mut self, input: &[f64]) {
        if self.n_x == 0 {
            // a gain (sensor unit, mixer): a few products, summed row by row; with one input
            // (a SISO loop) each row is the single product 0 + d v
            let m = self.n_in;
            let out = &mut self.buf[..self.n_out];
            if let [v] = *input {
                for (o, d) in out.iter_mut().zip(&self.gain) {
                    *o = 0.0 + d * v;
                }
            } else {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = self.gain[i * m..(i + 1) * m].iter().zip(input).fold(0.0, |acc, (d, v)| acc + d * v);
                }
            }
            return;
        }
        self.m.apply(&mut self.buf, self.n_out, self.n_x, input, &mut self.scratch);
    }

    /// The output of the last step (zero after a reset).
    pub fn output(&self) -> &[f64] {
        &self.buf[..self.n_out]
    }

    pub fn state(&self) -> &[f64] {
        &self.buf[self.n_out..self.n_out + self.n_x]
    }
    pub fn set_state(&mut self, x: &[f64]) {
        self.buf[self.n_out..self.n_out + self.n_x].copy_from_slice(x);
    }
    /// Restore the output of the last step (checkpoints).
    pub fn set_output(&mut self, out: &[f64]) {
        self.buf[..self.n_out].copy_from_slice(out);
    }
    /// State and output to zero.
    pub fn reset(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
    }
}
