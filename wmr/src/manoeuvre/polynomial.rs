//! Certified bounds of a polynomial over an interval, from its Bernstein form.
//!
//! A polynomial of degree n on `[0, T]`, written in the Bernstein basis of that interval,
//! lies within the range of its Bernstein coefficients, and the end coefficients are its
//! end values. Halving the interval (de Casteljau) tightens the bound quadratically, so a
//! branch and bound over halves finds the largest magnitude to a relative 1e-9 in a few
//! dozen subdivisions for the degrees a manoeuvre file may hold.

/// Relative gap between the certified upper bound and the largest value found at which
/// the search stops.
const GAP: f64 = 1e-9;
/// The most subdivisions of one search (each costs O(n^2) for degree n).
const MAX_SPLITS: usize = 4096;

/// The largest |p(t)| over `[0, t_end]` for `p(t) = sum_k c_k t^k`, to a relative 1e-9.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// A certified upper bound of |p| over the interval.
    pub bound: f64,
    /// |p| at `t`: the largest value found, at most `bound`.
    pub value: f64,
    /// Where `value` is reached, s.
    pub t: f64,
}

/// The peak of |p(t)| over `[0, t_end]` (`t_end > 0` and finite); coefficients lowest
/// power first.
pub fn peak(coefficients: &[f64], t_end: f64) -> Peak {
    let n = coefficients.len();
    if n == 0 {
        return Peak {
            bound: 0.0,
            value: 0.0,
            t: 0.0,
        };
    }
    // p(s T) in s on [0, 1]: a_k = c_k T^k, then the Bernstein coefficients
    // b_j = sum_{k <= j} C(j, k) / C(n-1, k) a_k.
    let degree = n - 1;
    let a: Vec<f64> = coefficients
        .iter()
        .enumerate()
        .map(|(k, c)| c * t_end.powi(k as i32))
        .collect();
    let b: Vec<f64> = (0..n)
        .map(|j| {
            (0..=j)
                .map(|k| binomial(j, k) / binomial(degree, k) * a[k])
                .sum()
        })
        .collect();
    let mut best = Peak {
        bound: 0.0,
        value: b[0].abs(),
        t: 0.0,
    };
    consider(&mut best, b[degree].abs(), t_end);
    // Intervals (s0, s1, coefficients) still to examine.
    let mut open = vec![(0.0, 1.0, b)];
    let mut splits = 0;
    let mut bound = 0.0_f64;
    while let Some((s0, s1, b)) = open.pop() {
        let upper = b.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if upper <= best.value * (1.0 + GAP) {
            continue;
        }
        if splits == MAX_SPLITS {
            bound = bound.max(upper);
            continue;
        }
        splits += 1;
        let (left, right) = halve(&b);
        let mid = 0.5 * (s0 + s1);
        consider(&mut best, right[0].abs(), mid * t_end);
        open.push((s0, mid, left));
        open.push((mid, s1, right));
    }
    best.bound = bound.max(best.value * (1.0 + GAP));
    best
}

fn consider(best: &mut Peak, value: f64, t: f64) {
    if value > best.value {
        best.value = value;
        best.t = t;
    }
}

/// de Casteljau at s = 1/2: the Bernstein coefficients of the two halves.
fn halve(b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = b.len();
    let mut work = b.to_vec();
    let mut left = Vec::with_capacity(n);
    let mut right = vec![0.0; n];
    for level in 0..n {
        left.push(work[0]);
        right[n - 1 - level] = work[n - 1 - level];
        for i in 0..n - 1 - level {
            work[i] = 0.5 * (work[i] + work[i + 1]);
        }
    }
    (left, right)
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The coefficients of dp/dt, lowest power first.
pub fn derivative(coefficients: &[f64]) -> Vec<f64> {
    coefficients
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, c)| k as f64 * c)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn horner(c: &[f64], t: f64) -> f64 {
        c.iter().rev().fold(0.0, |acc, x| acc * t + x)
    }

    /// The peak against a dense sampling (which can only under-estimate it): the found
    /// value is at least the sampled maximum less the sampling's own error, and the
    /// bound is at most 1e-9 above the value.
    #[test]
    fn peak_brackets_a_dense_sampling() {
        let cases: [(&[f64], f64); 5] = [
            (&[0.0, 0.0, 0.1152, -0.04608, 0.00576, -0.0002304], 10.0),
            (&[1.0, -3.0, 3.0, -1.0], 2.0),
            (&[0.0, 1.0], 5.0),
            (&[-2.0], 1.0),
            (&[0.3, -1.7, 0.2, 4.0, -2.5, 0.1, 0.9], 1.3),
        ];
        for (c, t_end) in cases {
            let p = peak(c, t_end);
            let sampled = (0..=100_000)
                .map(|i| horner(c, t_end * i as f64 / 100_000.0).abs())
                .fold(0.0_f64, f64::max);
            assert!(
                p.value >= sampled * (1.0 - 1e-9),
                "{c:?}: {p:?} vs {sampled}"
            );
            assert!(p.bound >= p.value && p.bound <= p.value * (1.0 + 2e-9) + 1e-300);
            assert!((horner(c, p.t).abs() - p.value).abs() <= 1e-12 * p.value.max(1.0));
        }
    }

    /// The quartic (t - 1)^4 on [0, 3] peaks at t = 3 with 16; its interior zero does
    /// not fool the bound.
    #[test]
    fn peak_of_a_known_quartic() {
        let p = peak(&[1.0, -4.0, 6.0, -4.0, 1.0], 3.0);
        assert!((p.value - 16.0).abs() < 1e-12);
        assert_eq!(p.t, 3.0);
    }
}
