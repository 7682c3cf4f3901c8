//! A deterministic, vectorisable `exp` for the likelihood kernel.
//!
//! Pure IEEE arithmetic (Cody–Waite range reduction, degree-13 Taylor polynomial in Horner
//! form with fused multiply-adds, exponent built from the bits), so it gives the same bits on
//! every platform and vector width, unlike libm's `exp`. Accuracy: within a few ulp of the
//! exact value on the domain used here, x ∈ [−708, 0]; below −708 it returns 0 (the exact
//! value is < 3·10⁻³⁰⁸, a relative weight no sum of probabilities here can notice).

const LOG2E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split so that k·LN2_HI is exact for |k| < 2¹¹.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5·2⁵²: adding and subtracting it rounds to the nearest integer.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// Below this, return 0.
pub(crate) const FLUSH_BELOW: f64 = -708.0;

/// e^x for x ≤ 0 (see the module documentation).
#[inline(always)]
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    let xc = x.max(FLUSH_BELOW);
    let shifted = xc.mul_add(LOG2E, SHIFTER);
    let k = shifted - SHIFTER;
    let r = (-k).mul_add(LN2_LO, (-k).mul_add(LN2_HI, xc));
    // Σ r^n / n!, n = 0..13.
    let mut p: f64 = 1.0 / 6_227_020_800.0;
    p = p.mul_add(r, 1.0 / 479_001_600.0);
    p = p.mul_add(r, 1.0 / 39_916_800.0);
    p = p.mul_add(r, 1.0 / 3_628_800.0);
    p = p.mul_add(r, 1.0 / 362_880.0);
    p = p.mul_add(r, 1.0 / 40_320.0);
    p = p.mul_add(r, 1.0 / 5_040.0);
    p = p.mul_add(r, 1.0 / 720.0);
    p = p.mul_add(r, 1.0 / 120.0);
    p = p.mul_add(r, 1.0 / 24.0);
    p = p.mul_add(r, 1.0 / 6.0);
    p = p.mul_add(r, 0.5);
    p = p.mul_add(r, 1.0);
    p = p.mul_add(r, 1.0);
    // 2^k from the integer in the low bits of `shifted` (k ∈ [−1022, 0]).
    let ki = (shifted.to_bits() as i64).wrapping_sub(SHIFTER.to_bits() as i64);
    let scale = f64::from_bits(((ki + 1023) as u64) << 52);
    if x < FLUSH_BELOW { 0.0 } else { p * scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_to_libm_over_the_domain() {
        let mut worst = 0.0f64;
        let mut x = 0.0;
        while x > -707.9 {
            let (a, b) = (exp_nonpositive(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
            x -= 0.0137;
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }
}
