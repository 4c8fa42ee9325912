//! The elementary functions of the models with the same bits on every
//! platform: the `libm` crate's (a port of musl's), not the platform C
//! library's, whose last bits differ (glibc's and mingw's `tanh`, say), so
//! that an FMU's win64 binary computes its linux64 binary's trajectory bit
//! for bit. The generated f64 code calls these by path, `Scalar for f64` and
//! the run-time models use them, and the generator folds its constants with
//! the same functions. `sqrt` and `abs` are exact in IEEE arithmetic and are
//! not here; `powi` is the compiler's on every platform.

pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}
pub fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}
pub fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}
/// `x^e` for a real exponent.
pub fn powf(x: f64, e: f64) -> f64 {
    libm::pow(x, e)
}

#[cfg(test)]
mod tests {
    /// Each function agrees with the platform's to a few ulps over many
    /// arguments (they are both faithful; only the last bits may differ).
    #[test]
    fn agrees_with_the_platform_to_ulps() {
        type F = fn(f64) -> f64;
        let fs: [(&str, F, F); 9] = [
            ("exp", super::exp, f64::exp),
            ("ln", super::ln, f64::ln),
            ("sin", super::sin, f64::sin),
            ("cos", super::cos, f64::cos),
            ("tan", super::tan, f64::tan),
            ("atan", super::atan, f64::atan),
            ("sinh", super::sinh, f64::sinh),
            ("cosh", super::cosh, f64::cosh),
            ("tanh", super::tanh, f64::tanh),
        ];
        for (name, ours, std) in fs {
            for k in 1..2000 {
                let x = (k as f64 * 0.0137 - 13.0) * if name == "ln" { -1.0 } else { 1.0 };
                let x = if name == "ln" { x.abs() } else { x };
                let (a, b) = (ours(x), std(x));
                assert!(
                    (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(f64::MIN_POSITIVE),
                    "{name}({x}): {a} vs {b}"
                );
            }
        }
        assert!((super::powf(2.0, 0.5) - std::f64::consts::SQRT_2).abs() <= f64::EPSILON);
    }
}
