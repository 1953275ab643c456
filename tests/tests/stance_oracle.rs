//! The controller's closed-form stance margin against an oracle: static equilibrium of the robot on
//! its contacts with Coulomb friction cones, a second-order cone program solved by clarabel (which
//! never enters `controller`).
//!
//! Oracle: contact forces `f_i` in the friction cones `||f_i - (n.f_i) n|| <= mu n.f_i` about the
//! ground normal `n`, balancing the (unit) weight through the centre of mass `c`:
//! `sum f_i = u` and `sum (p_i - c) x f_i = 0`, with `u` the up direction (minus gravity).
//!
//! * Sign: on random contact sets (1 to 8 contacts, small height differences, gravity tilted up to
//!   0.2 rad from the ground normal) the margin is positive exactly when the oracle is feasible.
//!   Contacts at different heights let friction shift the feasible region by up to about
//!   `mu * dh` (here 0.8 x 0.02 m), so cases within [`SIGN_BAND_M`] of the boundary are skipped.
//! * Value: on coplanar contacts with gravity along the normal, the margin equals the oracle's: inside,
//!   the least distance the centre of mass can move in any of [`DIRECTIONS`] directions and stay
//!   feasible (maximise `t` with `c + t d`); outside, minus the least distance to a feasible point.
//!   Tolerance [`VALUE_TOLERANCE_M`]: the direction sampling's `d (1 / cos(pi / DIRECTIONS) - 1)`
//!   (under 1e-4 m here) plus the solver's tolerance.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::{SecondOrderConeT, ZeroConeT},
};
use controller::stance::support_margin_m;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MU: f64 = 0.8;
const SIGN_BAND_M: f32 = 0.025;
const DIRECTIONS: usize = 180;
const VALUE_TOLERANCE_M: f32 = 1.0e-3;
const NORMAL: [f64; 3] = [0.0, 0.0, 1.0];

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// What the equilibrium SOCP adds to the contact forces.
enum Extra {
    /// Pure feasibility.
    None,
    /// Maximise `t` with the centre of mass at `c + t d` (`d` in the plane normal to `u`).
    Ray([f64; 3]),
    /// Minimise `r >= ||delta||` with the centre of mass at `c + delta1 e1 + delta2 e2`.
    Distance([f64; 3], [f64; 3]),
}

/// Solves the oracle; `None` if infeasible, else the optimal extra objective (0 for feasibility).
fn oracle(contacts: &[[f64; 3]], com: [f64; 3], up: [f64; 3], extra: &Extra) -> Option<f64> {
    let n = contacts.len();
    let nf = 3 * n;
    let nx = nf
        + match extra {
            Extra::None => 0,
            Extra::Ray(_) => 1,
            Extra::Distance(..) => 3,
        };
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut push = |r: usize, c: usize, v: f64| {
        if v != 0.0 {
            rows.push(r);
            cols.push(c);
            vals.push(v);
        }
    };
    // Force balance (rows 0..3) and moment balance about the centre of mass (rows 3..6).
    for (i, p) in contacts.iter().enumerate() {
        let r = [p[0] - com[0], p[1] - com[1], p[2] - com[2]];
        for k in 0..3 {
            push(k, 3 * i + k, 1.0);
        }
        // (r x f)_k as rows of the cross-product matrix.
        let m = [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]];
        for (k, m_row) in m.iter().enumerate() {
            for (j, &v) in m_row.iter().enumerate() {
                push(3 + k, 3 * i + j, v);
            }
        }
    }
    b.extend_from_slice(&up);
    b.extend_from_slice(&[0.0; 3]);
    match extra {
        Extra::None => {}
        Extra::Ray(d) => {
            for (k, v) in cross(*d, up).iter().enumerate() {
                push(3 + k, nf, -v);
            }
        }
        Extra::Distance(e1, e2) => {
            let (a, c) = (cross(*e1, up), cross(*e2, up));
            for (k, (va, vc)) in a.iter().zip(&c).enumerate() {
                push(3 + k, nf + 1, -va);
                push(3 + k, nf + 2, -vc);
            }
        }
    }
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(6)];
    // Friction cones: s = (mu n.f, t1.f, t2.f) = -A f.
    let (t1, t2) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let mut row = 6;
    for i in 0..n {
        for (k, axis) in [NORMAL.map(|x| x * MU), t1, t2].iter().enumerate() {
            for (j, v) in axis.iter().enumerate() {
                push(row + k, 3 * i + j, -v);
            }
        }
        b.extend_from_slice(&[0.0; 3]);
        cones.push(SecondOrderConeT(3));
        row += 3;
    }
    let mut q = vec![0.0; nx];
    match extra {
        Extra::None => {}
        Extra::Ray(_) => q[nf] = -1.0,
        Extra::Distance(..) => {
            for k in 0..3 {
                push(row + k, nf + k, -1.0);
            }
            b.extend_from_slice(&[0.0; 3]);
            cones.push(SecondOrderConeT(3));
            row += 3;
            q[nf] = 1.0;
        }
    }
    let a = CscMatrix::new_from_triplets(row, nx, rows, cols, vals);
    let p = CscMatrix::zeros((nx, nx));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).expect("well-formed");
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.obj_val),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        s => panic!("oracle did not converge: {s:?}"),
    }
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

fn random_contacts(rng: &mut ChaCha8Rng, height_spread_m: f64) -> Vec<[f64; 3]> {
    let n = rng.random_range(1..=8);
    (0..n)
        .map(|_| {
            [
                rng.random_range(-0.4..0.4),
                rng.random_range(-0.35..0.35),
                -0.45 + rng.random_range(-height_spread_m..=height_spread_m),
            ]
        })
        .collect()
}

#[test]
fn margin_sign_agrees_with_friction_cone_feasibility() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut checked, mut feasible) = (0, 0);
    for case in 0..400 {
        let contacts = random_contacts(&mut rng, 0.01);
        let com = [
            rng.random_range(-0.25..0.25),
            rng.random_range(-0.2..0.2),
            rng.random_range(0.2..0.4),
        ];
        let (tilt, heading): (f64, f64) = (rng.random_range(0.0..0.2), rng.random_range(0.0..6.3));
        let up = [
            tilt.sin() * heading.cos(),
            tilt.sin() * heading.sin(),
            tilt.cos(),
        ];
        let pts: Vec<[f32; 3]> = contacts.iter().map(|&p| f32x3(p)).collect();
        let margin = support_margin_m(&pts, f32x3(com), f32x3(up));
        if margin.abs() < SIGN_BAND_M {
            continue;
        }
        let ok = oracle(&contacts, com, up, &Extra::None).is_some();
        assert_eq!(
            margin > 0.0,
            ok,
            "case {case}: margin {margin} m, oracle feasible {ok}, {contacts:?} com {com:?} up {up:?}"
        );
        checked += 1;
        feasible += usize::from(ok);
    }
    println!("{checked} of 400 cases decided, {feasible} feasible");
    // Not vacuous: most cases are decided, and both answers occur.
    assert!(checked > 300, "{checked}");
    assert!(
        feasible > 40 && checked - feasible > 40,
        "{feasible} of {checked}"
    );
}

#[test]
fn margin_equals_the_oracle_on_coplanar_contacts() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let up = [0.0, 0.0, 1.0];
    let (e1, e2) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let mut inside_cases = 0;
    for case in 0..40 {
        let contacts = random_contacts(&mut rng, 0.0);
        let com = [
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            0.3,
        ];
        let pts: Vec<[f32; 3]> = contacts.iter().map(|&p| f32x3(p)).collect();
        let ours = support_margin_m(&pts, f32x3(com), f32x3(up));
        let theirs = if oracle(&contacts, com, up, &Extra::None).is_some() && ours > 0.0 {
            inside_cases += 1;
            (0..DIRECTIONS)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / DIRECTIONS as f64;
                    let d = [a.cos(), a.sin(), 0.0];
                    -oracle(&contacts, com, up, &Extra::Ray(d)).expect("c itself is feasible")
                })
                .fold(f64::INFINITY, f64::min)
        } else {
            -oracle(&contacts, com, up, &Extra::Distance(e1, e2)).expect("hull is not empty")
        };
        assert!(
            (f64::from(ours) - theirs).abs() < f64::from(VALUE_TOLERANCE_M),
            "case {case}: ours {ours} m, oracle {theirs} m, {} contacts",
            contacts.len()
        );
    }
    assert!(inside_cases >= 5, "{inside_cases}");
}
