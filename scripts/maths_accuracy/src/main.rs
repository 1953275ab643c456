//! Largest error of micromath's and libm's single-precision sin, cos, atan2 and sqrt against f64,
//! over 2 M points (angles in [-pi, pi), square roots of [0, 100)).

use micromath::F32Ext;

const N: usize = 2_000_000;

/// The largest `|f(x) - exact(x)|` (or relative, when `relative`) over the points `xs`.
fn max_error(
    xs: &[f32],
    f: impl Fn(f32) -> f32,
    exact: impl Fn(f64) -> f64,
    relative: bool,
) -> f64 {
    xs.iter()
        .map(|&x| {
            let want = exact(f64::from(x));
            let err = (f64::from(f(x)) - want).abs();
            if relative { err / want.abs().max(1e-30) } else { err }
        })
        .fold(0.0, f64::max)
}

fn main() {
    let pi = std::f32::consts::PI;
    let angles: Vec<f32> = (0..N).map(|i| -pi + 2.0 * pi * i as f32 / N as f32).collect();
    let squares: Vec<f32> = (1..N).map(|i| 100.0 * i as f32 / N as f32).collect();
    println!("| function | micromath | libm |");
    println!("|---|---|---|");
    let row = |name: &str, m: f64, l: f64| println!("| {name} | {m:.1e} | {l:.1e} |");
    row(
        "sin, abs",
        max_error(&angles, F32Ext::sin, f64::sin, false),
        max_error(&angles, libm::sinf, f64::sin, false),
    );
    row(
        "cos, abs",
        max_error(&angles, F32Ext::cos, f64::cos, false),
        max_error(&angles, libm::cosf, f64::cos, false),
    );
    row(
        "atan2(x, 0.7), abs",
        max_error(&angles, |x| F32Ext::atan2(x, 0.7), |x| x.atan2(0.7), false),
        max_error(&angles, |x| libm::atan2f(x, 0.7), |x| x.atan2(0.7), false),
    );
    row(
        "sqrt, relative",
        max_error(&squares, F32Ext::sqrt, f64::sqrt, true),
        max_error(&squares, libm::sqrtf, f64::sqrt, true),
    );
}
