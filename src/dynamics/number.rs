//! Numbers as a message shows them: with the digits they have, not the
//! noise of the arithmetic that made them (a time summed from steps of
//! 1 ms is 2.6559999999998185 s; it is shown as 2.656 s).
//!
//! ```
//! use maglev::dynamics::number::shown;
//! assert_eq!(shown(2.6559999999998185), "2.656");
//! assert_eq!(shown(8.354000000000001), "8.354");
//! assert_eq!(shown(0.1 + 0.2), "0.3");
//! assert_eq!(shown(1451.815583), "1451.815583");
//! assert_eq!(shown(f64::NAN), "NaN");
//! assert_eq!(shown(2e302), "2e302");
//! assert_eq!(shown(-1.5e-300), "-1.5e-300");
//! assert_eq!(shown(123456789.0), "123456789");
//! ```

/// `x` rounded to 12 significant digits, in the shortest form that reads
/// back as that rounded value.
pub fn shown(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    // beyond 1e15 or below 1e-9 the plain form is a run of zeros
    if (1e-9..1e15).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}
