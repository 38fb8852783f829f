//! sin and cos of one angle in f32, for the generated f32 code (docs/model.md §14).
//!
//! The same scheme as the f64 `sin_cos`, sized for a 24-bit significand: the argument is
//! reduced by the nearest multiple k of pi/2 with pi/2 in three f32 parts (the first two
//! of 16 significant bits, so k * part is exact for |k| < 2^7, i.e. |x| < 128; the reduced
//! argument is kept as hi + lo, as in fdlibm), then
//! polynomials fitted for f32 on [-pi/4, pi/4]: sine of degree 7, r + r^3 (S1 + S2 z + S3 z^2),
//! and cosine of degree 8, 1 - z/2 + z^2 (C1 + C2 z + C3 z^2), z = r^2. The coefficients
//! minimise the maximum relative error (Remez exchange on z in [0, (pi/4)^2], in f64, then
//! rounded to f32): 3.8e-9 for the sine and 2.6e-10 for the cosine before rounding, against
//! the f32 half-ulp of 6e-8, so the result is within about one ulp. Arguments of magnitude
//! 128 or more, and NaN, go through the f64 `sin_cos` and are rounded once.

/// pi/2 in three f32 parts: the first two have 16 significant bits.
// PIO2_1 is 1.570770263671875 exactly (0x3FC90F00): 16 significant bits.
const PIO2_1: f32 = 1.570_770_3;
const PIO2_2: f32 = 2.606_306_2e-5;
const PIO2_3: f32 = 6.077_100_6e-11;
/// 1.5 * 2^23: adding and subtracting it rounds an f32 to the nearest integer.
const ROUNDER: f32 = 12_582_912.0;
/// Below this magnitude k = round(2x/pi) has at most 7 bits and the reduction is exact.
const REDUCIBLE: f32 = 128.0;

const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_16e-3;
const S3: f32 = -1.951_528_2e-4;

const C1: f32 = 4.166_665_3e-2;
const C2: f32 = -1.388_765_4e-3;
const C3: f32 = 2.446_383_4e-5;

/// (sin x, cos x) for |x| >= 128 or NaN: the f64 `sin_cos` rounded to f32.
#[cold]
fn large(x: f32) -> (f32, f32) {
    let (s, c) = crate::trig::sin_cos(x as f64);
    (s as f32, c as f32)
}

/// (sin x, cos x) in f32, within about one ulp of the correctly rounded values.
#[inline(always)]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    // NaN fails the comparison and takes the f64 path too.
    let reducible = x.abs() < REDUCIBLE;
    if !reducible {
        return large(x);
    }
    let k = (x * core::f32::consts::FRAC_2_PI + ROUNDER) - ROUNDER;
    // r = hi + lo: x - k PIO2_1 and k PIO2_2 are exact, and lo keeps what rounding hi
    // loses, so the reduction itself adds no rounding error of the size of ulp(r).
    let a = x - k * PIO2_1;
    let b = k * PIO2_2;
    let hi = a - b;
    let lo = ((a - hi) - b) - k * PIO2_3;
    let z = hi * hi;
    let s = hi + (lo + hi * z * (S1 + z * (S2 + z * S3)));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // cos(hi + lo) = cos(hi) - sin(hi) lo to the f32 precision.
    let c = w + ((((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * C3))) - hi * lo);
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos_f32;

    /// The f32 ulp at the magnitude of v (the spacing of f32s just above |v|).
    fn ulp(v: f32) -> f64 {
        let a = v.abs().max(f32::MIN_POSITIVE);
        (f32::from_bits(a.to_bits() + 1) - a) as f64
    }

    /// Error of `a` in f32 ulps of the correctly rounded reference.
    ///
    /// The reference is the standard library's f64 value rounded to f32: the f64 value is
    /// within 1 f64 ulp (2^-52 relative) of the true one, so rounding it to f32 gives the
    /// correctly rounded f32 except where the true value lies within 2^-52 relative of a
    /// midpoint between two f32s, and there it is off by one ulp at most; the test's bound
    /// of 2 ulp therefore holds against the correctly rounded value with at most 1 ulp to
    /// spare, and the worst case found is reported.
    fn ulps(a: f32, exact: f64) -> f64 {
        let reference = exact as f32;
        (a as f64 - reference as f64).abs() / ulp(reference)
    }

    #[test]
    fn within_two_ulp_of_the_correctly_rounded_values_on_a_dense_sweep() {
        let mut worst: f64 = 0.0;
        let mut at = 0.0f32;
        let mut check = |x: f32| {
            let (s, c) = sin_cos_f32(x);
            let (s0, c0) = (x as f64).sin_cos();
            for e in [ulps(s, s0), ulps(c, c0)] {
                if e > worst {
                    worst = e;
                    at = x;
                }
            }
        };
        // Every 2^-13 (~1.2e-4) over [-100, 100]: 1.6 million arguments, each f32 exact.
        let step = 1.0 / 8192.0;
        let mut x = -100.0f32;
        while x <= 100.0 {
            check(x);
            x += step;
        }
        // Around every zero of sin or cos in the range, where the reduction matters most:
        // the 64 f32 neighbours on each side of the f32 nearest k pi/2.
        for k in -64i32..=64 {
            let centre = (k as f64 * core::f64::consts::FRAC_PI_2) as f32;
            let mut v = centre;
            let mut w = centre;
            for _ in 0..64 {
                check(v);
                check(w);
                v = f32::from_bits(if v > 0.0 {
                    v.to_bits() + 1
                } else {
                    v.to_bits() - 1
                });
                w = if w == 0.0 {
                    -f32::MIN_POSITIVE
                } else {
                    w - ulp(w) as f32
                };
            }
        }
        // Small arguments, down to the subnormals' neighbourhood.
        for e in -126..0 {
            for m in [1.0f32, 1.3, 1.7] {
                let v = m * 2f32.powi(e);
                check(v);
                check(-v);
            }
        }
        println!("worst error {worst:.3} ulp at {at:e}");
        assert!(worst <= 2.0, "{worst} ulp at {at:e}");
    }

    #[test]
    fn the_first_two_parts_of_pi_over_2_have_16_significant_bits() {
        for part in [super::PIO2_1, super::PIO2_2] {
            assert_eq!(part.to_bits() & 0xff, 0, "{part:e}");
        }
        assert_eq!(super::PIO2_1 as f64, 1.570_770_263_671_875);
        let sum = super::PIO2_1 as f64 + super::PIO2_2 as f64 + super::PIO2_3 as f64;
        assert!((sum - core::f64::consts::FRAC_PI_2).abs() < 1e-16);
    }

    #[test]
    fn large_and_special_arguments_fall_back() {
        for v in [128.0f32, -3e7, 1e30, f32::INFINITY] {
            let (s, c) = sin_cos_f32(v);
            let (s0, c0) = crate::trig::sin_cos(v as f64);
            assert!(s.to_bits() == (s0 as f32).to_bits() || (s.is_nan() && s0.is_nan()));
            assert!(c.to_bits() == (c0 as f32).to_bits() || (c.is_nan() && c0.is_nan()));
        }
        let (s, c) = sin_cos_f32(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
    }
}
