//! Real zeros of the rational functions of the interconversions: one
//! zero strictly between two poles, found by bisection without evaluating
//! the poles themselves.

/// The zero of `f` strictly inside `(a, b)` (a < b), where `f` has one
/// sign just right of `a` and the other just left of `b` (poles or not);
/// `None` if no sign change is found near the ends.
pub fn bracketed_root(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> Option<f64> {
    let width = b - a;
    let mut delta = 1e-9 * width;
    let (mut lo, mut hi);
    loop {
        lo = a + delta;
        hi = b - delta;
        if f(lo).signum() != f(hi).signum() {
            break;
        }
        delta *= 1e-3;
        if delta < width * 1e-300 || delta == 0.0 {
            return None;
        }
    }
    let f_lo = f(lo).signum();
    for _ in 0..300 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let fm = f(mid);
        if fm == 0.0 {
            return Some(mid);
        }
        if fm.signum() == f_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The zeros of `f` on the negative axis interlaced with its `poles`
/// (≤ 0, sorted from the nearest to 0): one between each pair and one
/// beyond the last, where `f` keeps a finite limit of the other sign at −∞.
pub fn interlaced_zeros(f: &impl Fn(f64) -> f64, poles: &[f64]) -> Vec<f64> {
    let mut zeros = Vec::with_capacity(poles.len());
    for w in poles.windows(2) {
        if let Some(z) = bracketed_root(f, w[1], w[0]) {
            zeros.push(z);
        }
    }
    if let Some(&last) = poles.last() {
        let near = f(last - 1e-9 * last.abs().max(f64::MIN_POSITIVE)).signum();
        let mut left = 2.0 * last.min(-f64::MIN_POSITIVE);
        for _ in 0..2000 {
            if f(left).signum() != near {
                if let Some(z) = bracketed_root(f, left, last) {
                    zeros.push(z);
                }
                break;
            }
            left *= 2.0;
        }
    }
    zeros
}
