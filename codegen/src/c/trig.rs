//! The static sin_cos functions of every emitted .c file: the same reductions, polynomials
//! and constants as `wmr_model`'s `sin_cos` and `sin_cos_f32`, so the C results match the
//! Rust ones to round-off.

/// `sin_cos` (double) and `sin_cos_f32` (float), as C99 text.
pub const SIN_COS: &str = r#"/* sin and cos of one angle, as wmr_model's sin_cos: x less the nearest multiple k of pi/2
 * (pi/2 in three parts, exact for |x| < 2^20 pi/2) with the reduction's rounding error
 * kept as a tail y1, then minimax polynomials of degree 13 (sine) and 14 (cosine) on
 * [-pi/4, pi/4] corrected by the tail, within one ulp; |x| >= 1e5 and NaN go to
 * <math.h>. */
static inline void sin_cos(double x, double *s, double *c)
{
    if (!(fabs(x) < 1e5)) {
        *s = sin(x);
        *c = cos(x);
        return;
    }
    const double k = (x * 0.6366197723675814 + 6755399441055744.0) - 6755399441055744.0;
    const double a = x - k * 1.57079632673412561417;
    const double w = k * 6.0771005063039659766e-11;
    const double y0 = a - w;
    const double y1 = ((a - y0) - w) - k * 2.0222662487111664558e-21;
    const double z = y0 * y0;
    const double v = z * y0;
    const double z2 = z * z;
    const double sr = (8.33333333332248946124e-3 + z * -1.98412698298579493134e-4)
        + z2 * ((2.75573137070700676789e-6 + z * -2.50507602534068634195e-8)
        + z2 * 1.58969099521155010221e-10);
    const double sn = y0 - ((z * (0.5 * y1 - v * sr) - y1) - v * -1.66666666666666324348e-1);
    const double cr = z * ((4.16666666666666019037e-2 + z * -1.38888888888741095749e-3)
        + z2 * ((2.48015872894767294178e-5 + z * -2.75573143513906633035e-7)
        + z2 * (2.08757232129817482790e-9 + z * -1.13596475577881948265e-11)));
    const double hz = 0.5 * z;
    const double h = 1.0 - hz;
    const double cs = h + (((1.0 - h) - hz) + (z * cr - y0 * y1));
    switch ((int)k & 3) {
    case 0: *s = sn; *c = cs; break;
    case 1: *s = cs; *c = -sn; break;
    case 2: *s = -sn; *c = -cs; break;
    default: *s = -cs; *c = sn; break;
    }
}

/* sin and cos of one angle in float, as wmr_model's sin_cos_f32: x less the nearest
 * multiple k of pi/2 (pi/2 in three float parts, the reduced argument kept as hi + lo,
 * exact for |x| < 128), then polynomials fitted for float on [-pi/4, pi/4] (degree 7 for
 * the sine, 8 for the cosine), within about one ulp; |x| >= 128 and NaN go through the
 * double sin_cos, rounded once. */
static inline void sin_cos_f32(float x, float *s, float *c)
{
    if (!(fabsf(x) < 128.0f)) {
        double sd, cd;
        sin_cos((double)x, &sd, &cd);
        *s = (float)sd;
        *c = (float)cd;
        return;
    }
    const float k = (x * 0.63661975f + 12582912.0f) - 12582912.0f;
    const float a = x - k * 1.570770263671875f;
    const float b = k * 2.6063062e-5f;
    const float hi = a - b;
    const float lo = ((a - hi) - b) - k * 6.0771006e-11f;
    const float z = hi * hi;
    const float sn = hi + (lo + hi * z * (-1.6666655e-1f + z * (8.33216e-3f + z * -1.9515282e-4f)));
    const float hz = 0.5f * z;
    const float w = 1.0f - hz;
    const float cs = w + ((((1.0f - w) - hz)
        + z * z * (4.1666653e-2f + z * (-1.3887654e-3f + z * 2.4463834e-5f))) - hi * lo);
    switch ((int)k & 3) {
    case 0: *s = sn; *c = cs; break;
    case 1: *s = cs; *c = -sn; break;
    case 2: *s = -sn; *c = -cs; break;
    default: *s = -cs; *c = sn; break;
    }
}
"#;
