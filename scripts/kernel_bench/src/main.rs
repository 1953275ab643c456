//! sgemm kernels on the learner's shapes: GFlop/s per kernel, medians of 5 repetitions.
//! `MATMUL_NUM_THREADS` sets matrixmultiply's own threads; rayon's pool is `RAYON_NUM_THREADS`.

use std::time::Instant;

/// `C (m x n) = A (m x k) B (k x n)`; `a_t` reads A as the transpose of a row-major `k x m` buffer.
struct Shape {
    name: &'static str,
    m: usize,
    k: usize,
    n: usize,
    a_t: bool,
}

const SHAPES: [Shape; 6] = [
    Shape {
        name: "PPO forward, layer 1 (12288x235 . 235x128)",
        m: 12288,
        k: 235,
        n: 128,
        a_t: false,
    },
    Shape {
        name: "PPO forward, hidden (12288x128 . 128x128)",
        m: 12288,
        k: 128,
        n: 128,
        a_t: false,
    },
    Shape {
        name: "PPO weight gradient, layer 1 (235x12288 . 12288x128)",
        m: 235,
        k: 12288,
        n: 128,
        a_t: true,
    },
    Shape {
        name: "student forward, layer 1 (10000x257 . 257x512)",
        m: 10000,
        k: 257,
        n: 512,
        a_t: false,
    },
    Shape {
        name: "student input gradient, layer 2 (10000x256 . 256x512)",
        m: 10000,
        k: 256,
        n: 512,
        a_t: false,
    },
    Shape {
        name: "student weight gradient, layer 2 (512x10000 . 10000x256)",
        m: 512,
        k: 10000,
        n: 256,
        a_t: true,
    },
];

/// Row-major strides of A as read: (row stride, column stride).
fn a_strides(s: &Shape) -> (isize, isize) {
    if s.a_t {
        (1, s.m as isize)
    } else {
        (s.k as isize, 1)
    }
}

fn mm(s: &Shape, a: &[f32], b: &[f32], c: &mut [f32]) {
    let (rsa, csa) = a_strides(s);
    unsafe {
        matrixmultiply::sgemm(
            s.m,
            s.k,
            s.n,
            1.0,
            a.as_ptr(),
            rsa,
            csa,
            b.as_ptr(),
            s.n as isize,
            1,
            0.0,
            c.as_mut_ptr(),
            s.n as isize,
            1,
        );
    }
}

fn gemm_crate(s: &Shape, a: &[f32], b: &[f32], c: &mut [f32], threads: usize) {
    let (rsa, csa) = a_strides(s);
    let par = if threads > 1 {
        gemm::Parallelism::Rayon(threads)
    } else {
        gemm::Parallelism::None
    };
    unsafe {
        gemm::gemm(
            s.m,
            s.n,
            s.k,
            c.as_mut_ptr(),
            1,
            s.n as isize,
            false,
            a.as_ptr(),
            csa,
            rsa,
            b.as_ptr(),
            1,
            s.n as isize,
            0.0,
            1.0,
            false,
            false,
            false,
            par,
        );
    }
}

/// The design under test: fixed chunks (independent of the thread count) on rayon, each chunk one
/// single-threaded matrixmultiply call; a reduction over k sums per-chunk partials in chunk order.
fn chunked(
    s: &Shape,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
    chunk: usize,
    partials: &mut [Vec<f32>],
) {
    use rayon::prelude::*;
    let (rsa, csa) = a_strides(s);
    if s.a_t {
        // Split k: partial products, then an ordered sum.
        partials.par_iter_mut().enumerate().for_each(|(p, out)| {
            let k0 = p * chunk;
            let kc = chunk.min(s.k - k0);
            unsafe {
                matrixmultiply::sgemm(
                    s.m,
                    kc,
                    s.n,
                    1.0,
                    a.as_ptr().offset(k0 as isize * csa),
                    rsa,
                    csa,
                    b.as_ptr().add(k0 * s.n),
                    s.n as isize,
                    1,
                    0.0,
                    out.as_mut_ptr(),
                    s.n as isize,
                    1,
                );
            }
        });
        c.par_chunks_mut(s.n * 8).enumerate().for_each(|(i, rows)| {
            let (off, len) = (i * s.n * 8, rows.len());
            rows.copy_from_slice(&partials[0][off..off + len]);
            for p in &partials[1..] {
                for (x, y) in rows.iter_mut().zip(&p[off..off + len]) {
                    *x += y;
                }
            }
        });
    } else {
        c.par_chunks_mut(chunk * s.n)
            .enumerate()
            .for_each(|(i, rows)| {
                let r0 = i * chunk;
                let mc = rows.len() / s.n;
                unsafe {
                    matrixmultiply::sgemm(
                        mc,
                        s.k,
                        s.n,
                        1.0,
                        a.as_ptr().offset(r0 as isize * rsa),
                        rsa,
                        csa,
                        b.as_ptr(),
                        s.n as isize,
                        1,
                        0.0,
                        rows.as_mut_ptr(),
                        s.n as isize,
                        1,
                    );
                }
            });
    }
}

fn median_gflops(s: &Shape, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..5)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    2.0 * (s.m * s.k * s.n) as f64 / t[2] / 1e9
}

fn main() {
    let threads = rayon::current_num_threads();
    println!(
        "rayon threads {threads}, MATMUL_NUM_THREADS {:?}",
        std::env::var("MATMUL_NUM_THREADS").ok()
    );
    println!(
        "| shape | nalgebra | matrixmultiply | gemm 1 thread | gemm {threads} threads | chunked matrixmultiply on rayon |"
    );
    println!("|---|---|---|---|---|---|");
    for s in &SHAPES {
        let a: Vec<f32> = (0..s.m * s.k)
            .map(|i| ((i * 7919) % 1000) as f32 / 1000.0 - 0.5)
            .collect();
        let b: Vec<f32> = (0..s.k * s.n)
            .map(|i| ((i * 104729) % 1000) as f32 / 1000.0 - 0.5)
            .collect();
        let mut c = vec![0.0f32; s.m * s.n];
        let na = if s.a_t {
            nalgebra::DMatrix::from_row_slice(s.k, s.m, &a)
        } else {
            nalgebra::DMatrix::from_row_slice(s.m, s.k, &a)
        };
        let nb = nalgebra::DMatrix::from_row_slice(s.k, s.n, &b);
        let g_na = median_gflops(s, || {
            let r = if s.a_t {
                na.transpose() * &nb
            } else {
                &na * &nb
            };
            std::hint::black_box(r);
        });
        let g_mm = median_gflops(s, || mm(s, &a, &b, &mut c));
        let reference = c.clone();
        let g_g1 = median_gflops(s, || gemm_crate(s, &a, &b, &mut c, 1));
        let g_gn = median_gflops(s, || gemm_crate(s, &a, &b, &mut c, threads));
        let chunk: usize = std::env::var(if s.a_t { "K_CHUNK" } else { "ROW_CHUNK" })
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(if s.a_t { 1024 } else { 256 });
        let mut partials = vec![vec![0.0f32; s.m * s.n]; s.k.div_ceil(chunk)];
        let chunk_rows = if s.a_t { chunk } else { chunk };
        let g_ch = median_gflops(s, || {
            chunked(
                s,
                &a,
                &b,
                &mut c,
                chunk_rows,
                if s.a_t { &mut partials } else { &mut [] },
            )
        });
        let err = c
            .iter()
            .zip(&reference)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 1e-2 * (s.k as f32).sqrt(), "chunked differs by {err}");
        println!(
            "| {} | {g_na:.1} | {g_mm:.1} | {g_g1:.1} | {g_gn:.1} | {g_ch:.1} |",
            s.name
        );
    }
}
