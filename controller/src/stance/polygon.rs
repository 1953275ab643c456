//! The signed distance of the centre of mass to the support polygon, in closed form.
//!
//! Project the contacts along gravity onto a plane, take their convex hull (Andrew's monotone chain on
//! at most [`MAX_CONTACTS`] points, in fixed arrays) and measure the centre of mass against its edges:
//! inside, the distance to the nearest edge line (positive); outside, minus the distance to the
//! nearest point of the polygon. One or two contacts give a point or a segment, whose margin is never
//! positive: a robot on two contacts is not statically stable.

/// Largest number of contacts in a support polygon: four feet and four knee wheels.
pub const MAX_CONTACTS: usize = 8;

/// The margin reported without any contact or without a usable gravity direction, m: far outside any
/// polygon the robot can make, so every check treats it as unsupported.
pub const NO_SUPPORT_MARGIN_M: f32 = -10.0;

/// Points closer than this, m, or edges turning by less than this cross product, m^2, are merged:
/// well below the contacts' kinematic accuracy, well above f32 rounding at robot scale.
const GEOMETRY_EPS: f32 = 1.0e-6;

type P2 = [f32; 2];

fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross2(o: P2, a: P2, b: P2) -> f32 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn norm2(v: P2) -> f32 {
    libm::sqrtf(v[0] * v[0] + v[1] * v[1])
}

/// Distance of the origin to the segment `a`-`b`.
fn origin_to_segment(a: P2, b: P2) -> f32 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > GEOMETRY_EPS * GEOMETRY_EPS {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm2([a[0] + t * d[0], a[1] + t * d[1]])
}

/// The signed margin, m, of `com_m` to the support polygon of `contacts_m` (both in one frame, for
/// example the base frame), projected along `up` (any non-zero length; the opposite of gravity).
///
/// Positive inside (distance to the nearest edge), zero on the boundary, negative outside (minus the
/// distance to the polygon). At most [`MAX_CONTACTS`] contacts are used; without any, or with `up`
/// shorter than 0.5 or non-finite, the result is [`NO_SUPPORT_MARGIN_M`]. Never panics; finite for
/// finite input.
pub fn support_margin_m(contacts_m: &[[f32; 3]], com_m: [f32; 3], up: [f32; 3]) -> f32 {
    let up_norm = libm::sqrtf(dot3(up, up));
    let n = contacts_m.len().min(MAX_CONTACTS);
    if n == 0 || up_norm.is_nan() || up_norm < 0.5 || !up_norm.is_finite() {
        return NO_SUPPORT_MARGIN_M;
    }
    let u = [up[0] / up_norm, up[1] / up_norm, up[2] / up_norm];
    // An orthonormal basis (e1, e2) of the plane normal to u.
    let helper = if u[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let h = dot3(helper, u);
    let e1 = [
        helper[0] - h * u[0],
        helper[1] - h * u[1],
        helper[2] - h * u[2],
    ];
    let e1_norm = libm::sqrtf(dot3(e1, e1));
    let e1 = [e1[0] / e1_norm, e1[1] / e1_norm, e1[2] / e1_norm];
    let e2 = [
        u[1] * e1[2] - u[2] * e1[1],
        u[2] * e1[0] - u[0] * e1[2],
        u[0] * e1[1] - u[1] * e1[0],
    ];
    // Contacts relative to the centre of mass, so the centre of mass is the origin of the plane.
    let mut pts = [[0.0f32; 2]; MAX_CONTACTS];
    for (p, c) in pts.iter_mut().zip(contacts_m.iter().take(n)) {
        let d = [c[0] - com_m[0], c[1] - com_m[1], c[2] - com_m[2]];
        *p = [dot3(d, e1), dot3(d, e2)];
    }
    let mut hull = [[0.0f32; 2]; 2 * MAX_CONTACTS];
    let m = convex_hull(pts.get_mut(..n).unwrap_or_default(), &mut hull);
    let margin = signed_margin(hull.get(..m).unwrap_or_default());
    if margin.is_finite() {
        margin
    } else {
        NO_SUPPORT_MARGIN_M
    }
}

/// Andrew's monotone chain: writes the hull of `pts` counter-clockwise into `hull` (no repeated first
/// point, collinear points dropped) and returns its length. Sorts `pts` in place. Uses at most
/// [`MAX_CONTACTS`] points (the chain then fits `hull`: it writes at most two per point).
fn convex_hull(pts: &mut [P2], hull: &mut [P2; 2 * MAX_CONTACTS]) -> usize {
    let n = pts.len().min(MAX_CONTACTS);
    let pts = pts.get_mut(..n).unwrap_or_default();
    // Insertion sort by (x, y): at most eight points, no allocation, total order (no NaN reaches here
    // from validated frames; a NaN compares false and simply stays in place).
    for i in 1..n {
        let mut j = i;
        while j > 0
            && pts
                .get(j)
                .zip(pts.get(j - 1))
                .is_some_and(|(a, b)| precedes(*a, *b))
        {
            pts.swap(j, j - 1);
            j -= 1;
        }
    }
    if n < 3 {
        for (h, p) in hull.iter_mut().zip(pts.iter()) {
            *h = *p;
        }
        if let [a, b] = pts
            && norm2([b[0] - a[0], b[1] - a[1]]) < GEOMETRY_EPS
        {
            return 1;
        }
        return n;
    }
    let mut k = 0;
    for &p in pts.iter() {
        while k >= 2 && drops_last(hull, k, p) {
            k -= 1;
        }
        push(hull, &mut k, p);
    }
    let lower = k + 1;
    for &p in pts.iter().rev().skip(1) {
        while k >= lower && drops_last(hull, k, p) {
            k -= 1;
        }
        push(hull, &mut k, p);
    }
    // The chain ends where it started.
    let m = k.saturating_sub(1).max(1);
    if let [a, b] = hull.get(..m).unwrap_or_default()
        && norm2([b[0] - a[0], b[1] - a[1]]) < GEOMETRY_EPS
    {
        return 1;
    }
    m
}

/// Whether `a` comes before `b` in (x, y) order.
fn precedes(a: P2, b: P2) -> bool {
    a[0] < b[0] || (a[0] == b[0] && a[1] < b[1])
}

/// Whether the chain's last point `hull[k - 1]` goes: `hull[k - 2]`, `hull[k - 1]` and `p` do not
/// turn counter-clockwise by more than the geometry tolerance (false where the chain is shorter
/// than two).
fn drops_last(hull: &[P2], k: usize, p: P2) -> bool {
    matches!(
        hull.get(k.wrapping_sub(2)..k),
        Some(&[a, b]) if cross2(a, b, p) <= GEOMETRY_EPS * GEOMETRY_EPS
    )
}

/// Appends `p` to the chain at `k` (a full chain, which [`convex_hull`]'s bound rules out, keeps
/// its length).
fn push(hull: &mut [P2], k: &mut usize, p: P2) {
    if let Some(slot) = hull.get_mut(*k) {
        *slot = p;
        *k += 1;
    }
}

/// Signed margin of the origin to the convex polygon `hull` (counter-clockwise).
fn signed_margin(hull: &[P2]) -> f32 {
    match *hull {
        [] => NO_SUPPORT_MARGIN_M,
        [a] => -norm2(a),
        [a, b] => -origin_to_segment(a, b),
        _ => {
            let mut inside = true;
            let mut edge_line = f32::INFINITY;
            let mut to_boundary = f32::INFINITY;
            // Each edge (a, b), the last one closing the polygon.
            for (&a, &b) in hull.iter().zip(hull.iter().cycle().skip(1)) {
                let len = norm2([b[0] - a[0], b[1] - a[1]]);
                // Signed distance to the edge's line, positive on the inner (left) side.
                let d = cross2(a, b, [0.0, 0.0]) / len;
                if d < 0.0 {
                    inside = false;
                }
                edge_line = edge_line.min(d);
                to_boundary = to_boundary.min(origin_to_segment(a, b));
            }
            if inside { edge_line } else { -to_boundary }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: [f32; 3] = [0.0, 0.0, 1.0];
    const SQUARE: [[f32; 3]; 4] = [
        [0.5, 0.5, -0.5],
        [0.5, -0.5, -0.5],
        [-0.5, 0.5, -0.5],
        [-0.5, -0.5, -0.5],
    ];

    #[test]
    fn square_margin_is_the_distance_to_the_nearest_edge() {
        assert!((support_margin_m(&SQUARE, [0.0, 0.0, 0.3], UP) - 0.5).abs() < 1e-6);
        assert!((support_margin_m(&SQUARE, [0.3, 0.1, 0.3], UP) - 0.2).abs() < 1e-6);
        // Outside beyond an edge, and beyond a corner.
        assert!((support_margin_m(&SQUARE, [0.8, 0.0, 0.3], UP) + 0.3).abs() < 1e-6);
        let corner = support_margin_m(&SQUARE, [0.8, 0.9, 0.3], UP);
        assert!((corner + 0.5).abs() < 1e-6, "{corner}");
    }

    #[test]
    fn order_and_interior_points_do_not_matter() {
        let shuffled = [SQUARE[2], SQUARE[0], [0.1, 0.0, -0.5], SQUARE[3], SQUARE[1]];
        let a = support_margin_m(&SQUARE, [0.2, -0.1, 0.0], UP);
        let b = support_margin_m(&shuffled, [0.2, -0.1, 0.0], UP);
        assert!((a - b).abs() < 1e-6);
    }

    #[test]
    fn tilting_gravity_moves_the_projected_com() {
        // Gravity leaning towards +x by 0.3 rad: a com 0.5 m above the contacts projects
        // 0.5 tan(0.3) = 0.155 m further forward.
        let up = [-libm::sinf(0.3), 0.0, libm::cosf(0.3)];
        let level = support_margin_m(&SQUARE, [0.0, 0.0, 0.0], up);
        let high = support_margin_m(&SQUARE, [0.0, 0.0, 0.5], up);
        assert!(high < level - 0.1, "{level} {high}");
    }

    #[test]
    fn fewer_than_three_contacts_are_never_stable() {
        let two = [SQUARE[0], SQUARE[3]];
        assert!(support_margin_m(&two, [0.0, 0.0, 0.0], UP).abs() < 1e-6);
        assert!(support_margin_m(&two, [0.1, -0.1, 0.0], UP) < -0.1);
        assert!((support_margin_m(&SQUARE[..1], [0.5, 0.2, 0.0], UP) + 0.3).abs() < 1e-6);
        assert_eq!(support_margin_m(&[], [0.0; 3], UP), NO_SUPPORT_MARGIN_M);
        let same = [SQUARE[0]; 4];
        assert!((support_margin_m(&same, [0.5, 0.2, 0.0], UP) + 0.3).abs() < 1e-6);
    }

    #[test]
    fn degenerate_input_is_unsupported_not_a_panic() {
        assert_eq!(
            support_margin_m(&SQUARE, [0.0; 3], [0.0; 3]),
            NO_SUPPORT_MARGIN_M
        );
        assert_eq!(
            support_margin_m(&SQUARE, [0.0; 3], [f32::NAN, 0.0, 1.0]),
            NO_SUPPORT_MARGIN_M
        );
        let nan = [[f32::NAN; 3]; 4];
        assert!(support_margin_m(&nan, [0.0; 3], UP).is_finite());
    }
}
