//! Sparse matrices of the FEM: triplet (coordinate) assembly and compressed sparse rows.
//!
//! Element matrices are scattered as triplets; [`Triplets::to_csr`] sorts them and sums the
//! duplicates once, which is the whole cost of assembly. The CSR arrays are those of
//! `scipy.sparse.csr_matrix((data, indices, indptr))`, so the binding hands them over as they are.

/// Entries (row, column, value) of a matrix under assembly; duplicates add up.
#[derive(Debug, Clone, Default)]
pub struct Triplets {
    pub nrows: usize,
    pub ncols: usize,
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub vals: Vec<f64>,
}

/// Compressed sparse rows with sorted, unique column indices in each row.
#[derive(Debug, Clone, PartialEq)]
pub struct Csr {
    pub nrows: usize,
    pub ncols: usize,
    pub indptr: Vec<usize>,
    pub indices: Vec<usize>,
    pub data: Vec<f64>,
}

impl Triplets {
    pub fn new(nrows: usize, ncols: usize) -> Self {
        Self { nrows, ncols, ..Self::default() }
    }

    /// Add `value` at (`row`, `col`); exact zeros are skipped.
    pub fn push(&mut self, row: usize, col: usize, value: f64) {
        debug_assert!(row < self.nrows && col < self.ncols);
        if value != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(value);
        }
    }

    /// Scatter a dense element matrix `ke` (row-major `n` x `n`) onto the global `dofs`.
    pub fn scatter(&mut self, dofs: &[usize], ke: &[f64]) {
        let n = dofs.len();
        debug_assert_eq!(ke.len(), n * n);
        for (a, &i) in dofs.iter().enumerate() {
            for (b, &j) in dofs.iter().enumerate() {
                self.push(i, j, ke[a * n + b]);
            }
        }
    }

    /// Sort by row then column and sum duplicates (a counting sort on rows, then per-row sorts).
    pub fn to_csr(&self) -> Csr {
        let mut counts = vec![0usize; self.nrows + 1];
        for &r in &self.rows {
            counts[r + 1] += 1;
        }
        for r in 0..self.nrows {
            counts[r + 1] += counts[r];
        }
        let mut next = counts.clone();
        let mut order = vec![0usize; self.rows.len()];
        for (k, &r) in self.rows.iter().enumerate() {
            order[next[r]] = k;
            next[r] += 1;
        }
        let mut indptr = Vec::with_capacity(self.nrows + 1);
        let mut indices = Vec::with_capacity(self.rows.len());
        let mut data = Vec::with_capacity(self.rows.len());
        indptr.push(0);
        let mut row_entries: Vec<(usize, f64)> = Vec::new();
        for r in 0..self.nrows {
            row_entries.clear();
            row_entries.extend(order[counts[r]..counts[r + 1]].iter().map(|&k| (self.cols[k], self.vals[k])));
            row_entries.sort_unstable_by_key(|e| e.0);
            let mut k = 0;
            while k < row_entries.len() {
                let col = row_entries[k].0;
                let mut sum = 0.0;
                while k < row_entries.len() && row_entries[k].0 == col {
                    sum += row_entries[k].1;
                    k += 1;
                }
                indices.push(col);
                data.push(sum);
            }
            indptr.push(indices.len());
        }
        Csr { nrows: self.nrows, ncols: self.ncols, indptr, indices, data }
    }
}

impl Csr {
    /// The entries of row `r` as (column, value) pairs.
    pub fn row(&self, r: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let span = self.indptr[r]..self.indptr[r + 1];
        self.indices[span.clone()].iter().copied().zip(self.data[span].iter().copied())
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        (0..self.nrows).map(|r| self.row(r).map(|(c, v)| v * x[c]).sum()).collect()
    }

    /// y = Aᵀ x.
    pub fn mul_transpose_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.ncols];
        for (r, &xr) in x.iter().enumerate().take(self.nrows) {
            if xr != 0.0 {
                for (c, v) in self.row(r) {
                    y[c] += v * xr;
                }
            }
        }
        y
    }

    /// A + s B for B of the same shape (a merge of the sorted rows).
    pub fn plus_scaled(&self, b: &Csr, s: f64) -> Csr {
        debug_assert!(self.nrows == b.nrows && self.ncols == b.ncols);
        let mut indptr = Vec::with_capacity(self.nrows + 1);
        let mut indices = Vec::with_capacity(self.indices.len() + b.indices.len());
        let mut data = Vec::with_capacity(indices.capacity());
        indptr.push(0);
        for r in 0..self.nrows {
            let (mut x, mut y) = (self.row(r).peekable(), b.row(r).peekable());
            loop {
                let (col, value) = match (x.peek().copied(), y.peek().copied()) {
                    (Some((i, u)), Some((j, w))) if i == j => {
                        x.next();
                        y.next();
                        (i, u + s * w)
                    }
                    (Some((i, u)), Some((j, _))) if i < j => {
                        x.next();
                        (i, u)
                    }
                    (_, Some((j, w))) => {
                        y.next();
                        (j, s * w)
                    }
                    (Some((i, u)), None) => {
                        x.next();
                        (i, u)
                    }
                    (None, None) => break,
                };
                indices.push(col);
                data.push(value);
            }
            indptr.push(indices.len());
        }
        Csr { nrows: self.nrows, ncols: self.ncols, indptr, indices, data }
    }

    /// The sparse copy of a dense matrix (its nonzero entries).
    pub fn from_dense(a: &nalgebra::DMatrix<f64>) -> Csr {
        let mut t = Triplets::new(a.nrows(), a.ncols());
        for r in 0..a.nrows() {
            for c in 0..a.ncols() {
                t.push(r, c, a[(r, c)]);
            }
        }
        t.to_csr()
    }

    /// The dense row-major copy (for tests and small models).
    pub fn to_dense(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.nrows * self.ncols];
        for r in 0..self.nrows {
            for (c, v) in self.row(r) {
                d[r * self.ncols + c] += v;
            }
        }
        d
    }

    /// Largest |A - Aᵀ| entry relative to the largest |A| entry (0 for a symmetric matrix).
    pub fn asymmetry(&self) -> f64 {
        let n = self.nrows;
        let dense = self.to_dense();
        let scale = dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for i in 0..n {
            for j in 0..i {
                worst = worst.max((dense[i * n + j] - dense[j * n + i]).abs());
            }
        }
        if scale > 0.0 {
            worst / scale
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_add_and_columns_sort() {
        let mut t = Triplets::new(2, 3);
        t.push(1, 2, 1.0);
        t.push(0, 1, 2.0);
        t.push(1, 0, 3.0);
        t.push(1, 2, 4.0);
        t.push(0, 0, 0.0);
        let a = t.to_csr();
        assert_eq!(a.indptr, vec![0, 1, 3]);
        assert_eq!(a.indices, vec![1, 0, 2]);
        assert_eq!(a.data, vec![2.0, 3.0, 5.0]);
        assert_eq!(a.mul_vec(&[1.0, 10.0, 100.0]), vec![20.0, 503.0]);
        assert_eq!(a.mul_transpose_vec(&[1.0, 10.0]), vec![30.0, 2.0, 50.0]);
        let mut u = Triplets::new(2, 3);
        u.push(0, 1, 1.0);
        u.push(0, 2, 1.0);
        u.push(1, 1, 1.0);
        let sum = a.plus_scaled(&u.to_csr(), -2.0);
        assert_eq!(sum.to_dense(), vec![0.0, 0.0, -2.0, 3.0, -2.0, 5.0]);
        assert_eq!(sum.indices, vec![1, 2, 0, 1, 2], "an exact cancellation keeps its entry");
    }
}
