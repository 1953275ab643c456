//! The learner's matrix products: `matrixmultiply`'s single-threaded sgemm on fixed blocks of a
//! batch, the blocks spread over rayon's threads.
//!
//! **Determinism.** The blocks are fixed by [`ROW_BLOCK`] and [`REDUCTION_BLOCK`], never by the
//! thread count, and every block is one single-threaded sgemm call; a sum over the batch (weight
//! and bias gradients) adds the blocks' partial sums in block order. So the bits are the same on 1
//! thread and on 2 (`train/tests/threads.rs`), and on any machine that picks the same sgemm kernel
//! (`matrixmultiply` chooses AVX2+FMA, AVX or SSE2 at run time; its `threading` feature must stay
//! off, which this workspace never turns on).
//!
//! **Why this kernel.** Measured on the learner's shapes against nalgebra's product, plain
//! `matrixmultiply`, its own threading, and the `gemm` crate on 1 and 2 threads
//! (`scripts/kernel_bench.sh`; README, "Training throughput"): fixed blocks of 512 rows (2,048 for a
//! reduction) on rayon are as fast as the best of them on 2 cores, and the only one whose bits do
//! not depend on the thread count by construction.

use rayon::prelude::*;

use super::Batch;

/// Rows of a batch per block of a row-parallel product (each block is independent).
pub const ROW_BLOCK: usize = 512;

/// Rows of a batch per partial sum of a reduction over the batch (`A^T G`).
pub const REDUCTION_BLOCK: usize = 2048;

/// A read-only `rows x cols` matrix inside a slice: element `(r, c)` is
/// `data[r * row_stride + c * col_stride]`.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    row_stride: usize,
    col_stride: usize,
}

impl<'a> View<'a> {
    /// A row-major `rows x cols` matrix.
    pub fn row_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, cols, 1)
    }

    /// A column-major `rows x cols` matrix (nalgebra's layout).
    pub fn col_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, 1, rows)
    }

    /// # Panics
    /// If the last element lies past `data`.
    fn strided(
        data: &'a [f32],
        rows: usize,
        cols: usize,
        row_stride: usize,
        col_stride: usize,
    ) -> Self {
        if rows > 0 && cols > 0 {
            assert!(
                (rows - 1) * row_stride + (cols - 1) * col_stride < data.len(),
                "a {rows} x {cols} view past a slice of {}",
                data.len()
            );
        }
        Self {
            data,
            rows,
            cols,
            row_stride,
            col_stride,
        }
    }

    /// The transpose (no copy).
    pub fn t(self) -> Self {
        Self {
            rows: self.cols,
            cols: self.rows,
            row_stride: self.col_stride,
            col_stride: self.row_stride,
            data: self.data,
        }
    }

    /// Rows `first..first + count`.
    fn rows_from(self, first: usize, count: usize) -> Self {
        assert!(first + count <= self.rows);
        let start = if count == 0 {
            0
        } else {
            first * self.row_stride
        };
        Self::strided(
            &self.data[start..],
            count,
            self.cols,
            self.row_stride,
            self.col_stride,
        )
    }

    /// Columns `first..first + count`.
    #[cfg(test)]
    fn cols_from(self, first: usize, count: usize) -> Self {
        self.t().rows_from(first, count).t()
    }
}

/// `c = a b`, `c` row-major `a.rows x b.cols`, on the calling thread.
///
/// # Panics
/// If the shapes do not agree.
pub fn sgemm(a: View<'_>, b: View<'_>, c: &mut [f32]) {
    assert_eq!(a.cols, b.rows, "inner sizes differ");
    assert_eq!(c.len(), a.rows * b.cols, "output size");
    if a.cols == 0 {
        c.fill(0.0);
        return;
    }
    if c.is_empty() {
        return;
    }
    // SAFETY: `View::strided` checked that every element of `a` and `b` lies inside its slice, the
    // assertions above that `c` holds exactly `a.rows x b.cols` row-major numbers; `c` is borrowed
    // mutably and so aliases neither input. With beta 0, `c` is only written.
    unsafe {
        matrixmultiply::sgemm(
            a.rows,
            a.cols,
            b.cols,
            1.0,
            a.data.as_ptr(),
            a.row_stride as isize,
            a.col_stride as isize,
            b.data.as_ptr(),
            b.row_stride as isize,
            b.col_stride as isize,
            0.0,
            c.as_mut_ptr(),
            b.cols as isize,
            1,
        );
    }
}

/// `out = x b` over blocks of [`ROW_BLOCK`] rows in parallel; each block then goes through
/// `epilogue(first_row, block)` on the same thread, while it is in cache (the bias and activation).
///
/// # Panics
/// If the shapes do not agree.
pub fn matmul_rows(
    x: &Batch,
    b: View<'_>,
    out: &mut Batch,
    epilogue: impl Fn(usize, &mut [f32]) + Sync,
) {
    assert_eq!(x.cols(), b.rows, "inner sizes differ");
    out.reshape(x.rows(), b.cols);
    let (width, n) = (x.cols(), b.cols);
    let xv = View::row_major(x.as_slice(), x.rows(), width);
    out.as_mut_slice()
        .par_chunks_mut((ROW_BLOCK * n).max(1))
        .enumerate()
        .for_each(|(k, block)| {
            let first = k * ROW_BLOCK;
            sgemm(xv.rows_from(first, block.len() / n.max(1)), b, block);
            epilogue(first, block);
        });
}

/// The gradients of a layer's weights and bias over a batch: `wt_grad = a^T g` laid out as nalgebra
/// lays `W^T` (column-major `a.cols x g.cols`) and `bias_grad = 1^T g`, each a sum of partial sums
/// over blocks of [`REDUCTION_BLOCK`] rows added in block order. `scratch` holds the partial sums
/// (kept between calls, so that a training loop does not allocate).
///
/// # Panics
/// If the shapes do not agree.
pub fn batch_gradients(
    a: &Batch,
    g: &Batch,
    wt_grad: &mut [f32],
    bias_grad: &mut [f32],
    scratch: &mut Vec<f32>,
) {
    let (rows, m, n) = (a.rows(), a.cols(), g.cols());
    assert_eq!(g.rows(), rows, "batch sizes differ");
    assert_eq!(wt_grad.len(), m * n, "weight gradient size");
    assert_eq!(bias_grad.len(), n, "bias gradient size");
    let blocks = rows.div_ceil(REDUCTION_BLOCK).max(1);
    let part = m * n + n;
    scratch.resize(blocks * part, 0.0);
    let (av, gv) = (
        View::row_major(a.as_slice(), rows, m),
        View::row_major(g.as_slice(), rows, n),
    );
    scratch
        .par_chunks_mut(part)
        .enumerate()
        .for_each(|(k, partial)| {
            let first = k * REDUCTION_BLOCK;
            let count = REDUCTION_BLOCK.min(rows - first.min(rows));
            let (w, bias) = partial.split_at_mut(m * n);
            // W^T column-major (m x n) is row-major (n x m): g^T a.
            sgemm(
                gv.rows_from(first, count).t(),
                av.rows_from(first, count),
                w,
            );
            bias.fill(0.0);
            for r in first..first + count {
                for (s, v) in bias.iter_mut().zip(g.row(r)) {
                    *s += v;
                }
            }
        });
    sum_blocks(scratch, part, 0, wt_grad);
    sum_blocks(scratch, part, m * n, bias_grad);
}

/// `out[i] = sum_k blocks[k * part + offset + i]`, `k` in order, in parallel over `i`.
fn sum_blocks(blocks: &[f32], part: usize, offset: usize, out: &mut [f32]) {
    const SPAN: usize = 4096;
    out.par_chunks_mut(SPAN).enumerate().for_each(|(s, out)| {
        let start = offset + s * SPAN;
        out.copy_from_slice(&blocks[start..start + out.len()]);
        for block in blocks.chunks_exact(part).skip(1) {
            for (o, v) in out.iter_mut().zip(&block[start..]) {
                *o += v;
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: View<'_>, b: View<'_>) -> Vec<f32> {
        let mut c = vec![0.0f64; a.rows * b.cols];
        for r in 0..a.rows {
            for k in 0..a.cols {
                for j in 0..b.cols {
                    c[r * b.cols + j] += a.data[r * a.row_stride + k * a.col_stride] as f64
                        * b.data[k * b.row_stride + j * b.col_stride] as f64;
                }
            }
        }
        c.into_iter().map(|x| x as f32).collect()
    }

    fn numbers(n: usize, seed: usize) -> Vec<f32> {
        (0..n)
            .map(|i| ((i * 7919 + seed * 104_729) % 1000) as f32 / 500.0 - 1.0)
            .collect()
    }

    #[test]
    fn products_of_strided_views_match_the_naive_sum() {
        let (m, k, n) = (37, 19, 11);
        let (a, b) = (numbers(m * k, 1), numbers(k * n, 2));
        for (av, bv) in [
            (View::row_major(&a, m, k), View::row_major(&b, k, n)),
            (View::col_major(&a, m, k), View::col_major(&b, k, n)),
            (View::row_major(&a, k, m).t(), View::col_major(&b, n, k).t()),
        ] {
            let mut c = vec![0.0; m * n];
            sgemm(av, bv, &mut c);
            for (x, y) in c.iter().zip(naive(av, bv)) {
                assert!((x - y).abs() < 1e-4, "{x} against {y}");
            }
        }
        let sub = View::row_major(&a, m, k).rows_from(5, 7).cols_from(3, 4);
        let mut c = vec![0.0; 7 * 4];
        sgemm(sub, View::row_major(&b, 4, 4), &mut c);
        for (x, y) in c.iter().zip(naive(sub, View::row_major(&b, 4, 4))) {
            assert!((x - y).abs() < 1e-4);
        }
    }

    #[test]
    fn a_row_parallel_product_spans_blocks_and_runs_its_epilogue_per_row() {
        let (rows, k, n) = (ROW_BLOCK * 2 + 3, 5, 4);
        let x = Batch::from_rows(&numbers(rows * k, 3), rows, k);
        let w = numbers(k * n, 4);
        let mut out = Batch::default();
        matmul_rows(&x, View::row_major(&w, k, n), &mut out, |first, block| {
            for (r, row) in block.chunks_exact_mut(n).enumerate() {
                row[0] = (first + r) as f32;
            }
        });
        let want = naive(
            View::row_major(x.as_slice(), rows, k),
            View::row_major(&w, k, n),
        );
        for r in 0..rows {
            assert_eq!(out[(r, 0)], r as f32);
            for j in 1..n {
                assert!((out[(r, j)] - want[r * n + j]).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn batch_gradients_sum_every_row_once() {
        let (rows, m, n) = (REDUCTION_BLOCK * 2 + 17, 6, 3);
        let a = Batch::from_rows(&numbers(rows * m, 5), rows, m);
        let g = Batch::from_rows(&numbers(rows * n, 6), rows, n);
        let (mut wt, mut bias, mut scratch) = (vec![0.0; m * n], vec![0.0; n], Vec::new());
        batch_gradients(&a, &g, &mut wt, &mut bias, &mut scratch);
        let want = naive(
            View::row_major(a.as_slice(), rows, m).t(),
            View::row_major(g.as_slice(), rows, n),
        );
        for i in 0..m {
            for j in 0..n {
                // Column-major m x n.
                let (x, y) = (wt[i + j * m], want[i * n + j]);
                assert!((x - y).abs() < 1e-2, "{x} against {y}");
            }
        }
        for (j, b) in bias.iter().enumerate() {
            let sum: f64 = (0..rows).map(|r| g[(r, j)] as f64).sum();
            assert!((*b as f64 - sum).abs() < 1e-2);
        }
        let empty = Batch::zeros(0, m);
        batch_gradients(
            &empty,
            &Batch::zeros(0, n),
            &mut wt,
            &mut bias,
            &mut scratch,
        );
        assert!(wt.iter().chain(&bias).all(|&x| x == 0.0));
    }
}
