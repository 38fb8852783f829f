//! sin and cos of one angle in one inlined call, for the generated code.
//!
//! The standard library's `sin_cos` is an out-of-line libm call; the generated
//! functions evaluate several angles, and inlining lets them overlap. The
//! argument is reduced by the nearest multiple of pi/2 (Cody and Waite, with
//! pi/2 split in three parts, exact for |x| < 2^20 pi/2), then minimax
//! polynomials of degree 13 (sine) and 14 (cosine) on [-pi/4, pi/4] give the
//! result within about one unit in the last place. Arguments of magnitude
//! 1e5 or more, and NaN, go to the standard library.

// The constants are written with the digits they are published with; each
// rounds to the double it stands for.
#![allow(clippy::excessive_precision)]

/// pi/2 in three parts: the first two have trailing zero bits, so k * part is exact.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_8e-21;
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// (sin x, cos x) for |x| >= 1e5 or NaN: the standard library's.
#[cfg(feature = "std")]
#[cold]
fn large(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// (sin x, cos x) for |x| >= 1e5 or NaN without `std`: x less the nearest multiple of
/// 2 pi (in two parts), then the polynomials; about ulp(x) absolute, NaN beyond 4e15.
#[cfg(not(feature = "std"))]
#[cold]
fn large(x: f64) -> (f64, f64) {
    const TAU_HI: f64 = 6.283_185_307_179_586;
    const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
    if x.is_nan() || x.abs() >= 4e15 {
        return (f64::NAN, f64::NAN);
    }
    let n = (x * (1.0 / TAU_HI) + ROUNDER) - ROUNDER;
    sin_cos((x - n * TAU_HI) - n * TAU_LO)
}

/// (sin x, cos x), within about one ulp of the correctly rounded values.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // NaN fails the comparison and goes to the library too.
    let reducible = x.abs() < 1e5;
    if !reducible {
        return large(x);
    }
    let k = (x * core::f64::consts::FRAC_2_PI + ROUNDER) - ROUNDER;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c =
        w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    /// Error in units of the last place of the library's value (at least the ulp of 1e-300).
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = (b.abs().max(1e-300) * f64::EPSILON).max(f64::MIN_POSITIVE);
        (a - b).abs() / ulp
    }

    #[test]
    fn agrees_with_the_library_to_about_one_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -12_000.0f64;
        // A dense sweep, plus the quadrant boundaries, where reduction matters most.
        while x < 12_000.0 {
            for v in [x, x * 1e-3, x * 1e-7] {
                let (s, c) = sin_cos(v);
                let (s0, c0) = v.sin_cos();
                // Near zeros of sin or cos the relative error is measured against 1.
                worst = worst.max(ulps(s, s0).min((s - s0).abs() / f64::EPSILON));
                worst = worst.max(ulps(c, c0).min((c - c0).abs() / f64::EPSILON));
            }
            x += 0.012_345_678_9;
        }
        for k in -1000..1000 {
            let v = k as f64 * core::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            worst = worst
                .max((s - s0).abs() / f64::EPSILON)
                .max((c - c0).abs() / f64::EPSILON);
        }
        println!("worst error {worst:.2} ulp");
        assert!(worst <= 2.0, "{worst} ulp");
    }

    #[test]
    fn large_and_special_arguments_fall_back() {
        for v in [1e5, -3e7, 1e300, f64::INFINITY] {
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            assert!(s.to_bits() == s0.to_bits() || (s.is_nan() && s0.is_nan()));
            assert!(c.to_bits() == c0.to_bits() || (c.is_nan() && c0.is_nan()));
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
