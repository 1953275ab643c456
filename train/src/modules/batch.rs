//! A batch of samples: a dense row-major matrix, one sample per row.
//!
//! Row-major keeps each sample contiguous, so a batch splits into row blocks that threads own
//! outright (`par_chunks_mut`), and gathering a mini-batch is one copy per sample.

use std::ops::{Index, IndexMut};

/// `rows x cols` numbers, row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    rows: usize,
    cols: usize,
    data: Vec<f32>,
}

impl Batch {
    /// `rows x cols` zeros.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The first `rows * cols` numbers of `data`, read row by row.
    ///
    /// # Panics
    /// If `data` holds fewer than `rows * cols` numbers.
    pub fn from_rows(data: &[f32], rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: data[..rows * cols].to_vec(),
        }
    }

    /// `rows x cols` numbers from `f(row, col)`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                data.push(f(r, c));
            }
        }
        Self { rows, cols, data }
    }

    /// Makes this a `rows x cols` batch, keeping its allocation where it is large enough; the
    /// numbers are unspecified until written.
    pub fn reshape(&mut self, rows: usize, cols: usize) {
        self.rows = rows;
        self.cols = cols;
        self.data.resize(rows * cols, 0.0);
    }

    /// Makes this a copy of `other`, keeping its allocation where it is large enough (the derived
    /// `clone_from` would allocate anew).
    pub fn copy_from(&mut self, other: &Batch) {
        self.reshape(other.rows, other.cols);
        self.data.copy_from_slice(&other.data);
    }

    /// Makes this the rows `idx` of the row-major `src` (`cols` wide), in that order.
    ///
    /// # Panics
    /// If an index points past `src`.
    pub fn gather(&mut self, src: &[f32], cols: usize, idx: &[usize]) {
        self.reshape(idx.len(), cols);
        for (row, &i) in self.data.chunks_exact_mut(cols.max(1)).zip(idx) {
            row.copy_from_slice(&src[i * cols..(i + 1) * cols]);
        }
    }

    /// Number of samples.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Width of a sample.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The numbers, row-major.
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }

    /// The numbers, row-major, writable.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f32] {
        &self.data[r * self.cols..(r + 1) * self.cols]
    }

    /// Sum of squares of every number.
    pub fn norm_squared(&self) -> f32 {
        self.data.iter().map(|x| x * x).sum()
    }
}

impl Index<(usize, usize)> for Batch {
    type Output = f32;
    fn index(&self, (r, c): (usize, usize)) -> &f32 {
        debug_assert!(c < self.cols);
        &self.data[r * self.cols + c]
    }
}

impl IndexMut<(usize, usize)> for Batch {
    fn index_mut(&mut self, (r, c): (usize, usize)) -> &mut f32 {
        debug_assert!(c < self.cols);
        &mut self.data[r * self.cols + c]
    }
}
