//! Degree-7 polynomials in the two bases a flight needs: the monomial basis the Crazyflie
//! flies (`poly4d`: per piece a duration and 8 coefficients per axis, lowest degree first,
//! in the piece's own seconds) and the Bernstein basis on [0, 1], whose coefficients (the
//! Bézier control points) bound the curve: it lies in their convex hull, and so do its
//! derivatives' curves in the hulls of the differences (Farouki, "The Bernstein polynomial
//! basis: a centennial retrospective", CAGD 2012). Every certificate of the flight module
//! rests on that property.

/// Polynomial degree of a piece (8 coefficients), the Crazyflie's `poly4d`.
pub const DEGREE: usize = 7;
/// Coefficients per axis.
pub const COEFFS: usize = DEGREE + 1;

/// Binomial coefficient C(n, k) for n ≤ 14 (exact in f64).
pub fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Bernstein coefficients on u ∈ [0, 1] of the monomial polynomial Σ a_j t^j over t ∈ [0, d]
/// (u = t / d).
pub fn monomial_to_bernstein(a: &[f64; COEFFS], d: f64) -> [f64; COEFFS] {
    // In u the coefficients are a_j d^j; then b_i = Σ_{j ≤ i} C(i, j) / C(n, j) · (a_j d^j).
    let mut scaled = [0.0; COEFFS];
    let mut power = 1.0;
    for j in 0..COEFFS {
        scaled[j] = a[j] * power;
        power *= d;
    }
    let mut b = [0.0; COEFFS];
    for (i, bi) in b.iter_mut().enumerate() {
        *bi = (0..=i).map(|j| binomial(i, j) / binomial(DEGREE, j) * scaled[j]).sum();
    }
    b
}

/// Monomial coefficients in t ∈ [0, d] of the Bernstein polynomial with coefficients `b`
/// on u = t / d.
pub fn bernstein_to_monomial(b: &[f64; COEFFS], d: f64) -> [f64; COEFFS] {
    // c_j (in u) = C(n, j) Σ_{i ≤ j} (−1)^{j−i} C(j, i) b_i; then a_j = c_j / d^j.
    let mut a = [0.0; COEFFS];
    let mut power = 1.0;
    for (j, aj) in a.iter_mut().enumerate() {
        let c: f64 = (0..=j).map(|i| if (j - i) % 2 == 0 { 1.0 } else { -1.0 } * binomial(j, i) * b[i]).sum::<f64>()
            * binomial(DEGREE, j);
        *aj = c / power;
        power *= d;
    }
    a
}

/// The monomial polynomial Σ a_j t^j restricted to t ∈ [t0, t1], as monomial coefficients
/// of q(u) = p(t0 + (t1 − t0) u), u ∈ [0, 1].
pub fn restrict_monomial(a: &[f64; COEFFS], t0: f64, t1: f64) -> [f64; COEFFS] {
    // Taylor shift by t0 (repeated synthetic division), then scale by (t1 − t0)^j.
    let mut c = *a;
    for k in 0..COEFFS {
        for j in (k..COEFFS - 1).rev() {
            c[j] += t0 * c[j + 1];
        }
    }
    let h = t1 - t0;
    let mut power = 1.0;
    for cj in c.iter_mut() {
        *cj *= power;
        power *= h;
    }
    c
}

/// Value at t of the monomial polynomial (Horner).
pub fn eval_monomial(a: &[f64; COEFFS], t: f64) -> f64 {
    a.iter().rev().fold(0.0, |acc, &c| acc * t + c)
}

/// Value at u of the Bernstein polynomial (de Casteljau).
pub fn eval_bernstein(b: &[f64; COEFFS], u: f64) -> f64 {
    let mut w = *b;
    for level in 1..COEFFS {
        for i in 0..COEFFS - level {
            w[i] = (1.0 - u) * w[i] + u * w[i + 1];
        }
    }
    w[0]
}

/// The two halves [0, 1/2] and [1/2, 1] of a Bernstein polynomial, each re-parametrised
/// to [0, 1] (de Casteljau at 1/2).
pub fn split_half(b: &[f64; COEFFS]) -> ([f64; COEFFS], [f64; COEFFS]) {
    let mut w = *b;
    let mut left = [0.0; COEFFS];
    let mut right = [0.0; COEFFS];
    left[0] = w[0];
    right[DEGREE] = w[DEGREE];
    for level in 1..COEFFS {
        for i in 0..COEFFS - level {
            w[i] = 0.5 * (w[i] + w[i + 1]);
        }
        left[level] = w[0];
        right[DEGREE - level] = w[COEFFS - level - 1];
    }
    (left, right)
}

/// Control points of the r-th time derivative (degree 7 − r, in units per second^r) of
/// the Bernstein polynomial `b` over a piece of `d` seconds: n!/(n−r)! / d^r times the
/// r-th forward differences. Returns them in the first 8 − r entries.
pub fn derivative_points(b: &[f64; COEFFS], d: f64, r: usize) -> ([f64; COEFFS], usize) {
    let mut w = *b;
    let mut factor = 1.0;
    for level in 0..r {
        for i in 0..DEGREE - level {
            w[i] = w[i + 1] - w[i];
        }
        factor *= (DEGREE - level) as f64 / d;
    }
    let n = COEFFS - r;
    for wi in w.iter_mut().take(n) {
        *wi *= factor;
    }
    (w, n)
}

/// Least and greatest control point: the curve lies between them.
pub fn bounds(b: &[f64]) -> (f64, f64) {
    b.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn coeffs() -> impl Strategy<Value = [f64; COEFFS]> {
        prop::array::uniform8(-3.0f64..3.0)
    }

    proptest! {
        #[test]
        fn the_bases_convert_both_ways(a in coeffs(), d in 0.05f64..4.0) {
            let back = bernstein_to_monomial(&monomial_to_bernstein(&a, d), d);
            for t in [0.0, 0.3 * d, d] {
                let (p, q) = (eval_monomial(&a, t), eval_monomial(&back, t));
                prop_assert!((p - q).abs() <= 1e-9 * (1.0 + p.abs()), "{p} {q}");
            }
        }

        #[test]
        fn control_points_bound_the_curve_and_its_derivatives(a in coeffs(), d in 0.05f64..4.0) {
            let b = monomial_to_bernstein(&a, d);
            let (lo, hi) = bounds(&b);
            for k in 0..=200 {
                let t = d * k as f64 / 200.0;
                let v = eval_monomial(&a, t);
                prop_assert!(v >= lo - 1e-9 && v <= hi + 1e-9);
                prop_assert!((eval_bernstein(&b, t / d) - v).abs() <= 1e-8 * (1.0 + v.abs()));
                // first derivative against the monomial derivative
                let dv: f64 = (1..COEFFS).map(|j| j as f64 * a[j] * t.powi(j as i32 - 1)).sum();
                let (w, n) = derivative_points(&b, d, 1);
                let (dlo, dhi) = bounds(&w[..n]);
                prop_assert!(dv >= dlo - 1e-7 * (1.0 + dv.abs()) && dv <= dhi + 1e-7 * (1.0 + dv.abs()));
            }
        }

        #[test]
        fn halves_and_restrictions_are_the_same_curve(a in coeffs(), d in 0.05f64..4.0, s in 0.0f64..1.0) {
            let b = monomial_to_bernstein(&a, d);
            let (l, r) = split_half(&b);
            prop_assert!((eval_bernstein(&l, s) - eval_bernstein(&b, s / 2.0)).abs() < 1e-9 * (1.0 + b[0].abs()) + 1e-9);
            prop_assert!((eval_bernstein(&r, s) - eval_bernstein(&b, 0.5 + s / 2.0)).abs() < 1e-8);
            let (t0, t1) = (0.2 * d, 0.9 * d);
            let q = restrict_monomial(&a, t0, t1);
            let want = eval_monomial(&a, t0 + (t1 - t0) * s);
            prop_assert!((eval_monomial(&q, s) - want).abs() <= 1e-8 * (1.0 + want.abs()));
        }
    }
}
