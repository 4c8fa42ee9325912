//! Unit strings of the model files as SI base-unit exponents, for the
//! `UnitDefinitions` of a modelDescription.
//!
//! Grammar: factors separated by spaces, one optional `/` with the
//! denominator in parentheses or as the rest, exponents written after the
//! symbol (`m2`, `s^2`, `m^0.5` is rejected: FMI exponents are integers).

/// Exponents of kg, m, s, A, K, mol, cd, rad.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Dim(pub [i32; 8]);

impl Dim {
    /// `self + sign * o`, or `None` past the exponents an FMU's `BaseUnit` takes (i32).
    fn add(self, o: Dim, sign: i32) -> Option<Dim> {
        let mut d = self.0;
        for (a, b) in d.iter_mut().zip(o.0) {
            *a = a.checked_add(sign.checked_mul(b)?)?;
        }
        Some(Dim(d))
    }
    fn scale(self, k: i32) -> Option<Dim> {
        let mut d = self.0;
        for a in d.iter_mut() {
            *a = a.checked_mul(k)?;
        }
        Some(Dim(d))
    }
}

fn symbol(s: &str) -> Option<Dim> {
    // kg m s A K mol cd rad
    Some(Dim(match s {
        "1" => [0, 0, 0, 0, 0, 0, 0, 0],
        "kg" => [1, 0, 0, 0, 0, 0, 0, 0],
        "m" => [0, 1, 0, 0, 0, 0, 0, 0],
        "s" => [0, 0, 1, 0, 0, 0, 0, 0],
        "A" => [0, 0, 0, 1, 0, 0, 0, 0],
        "K" => [0, 0, 0, 0, 1, 0, 0, 0],
        "mol" => [0, 0, 0, 0, 0, 1, 0, 0],
        "cd" => [0, 0, 0, 0, 0, 0, 1, 0],
        "rad" => [0, 0, 0, 0, 0, 0, 0, 1],
        "Hz" => [0, 0, -1, 0, 0, 0, 0, 0],
        "N" => [1, 1, -2, 0, 0, 0, 0, 0],
        "V" => [1, 2, -3, -1, 0, 0, 0, 0],
        "Ohm" => [1, 2, -3, -2, 0, 0, 0, 0],
        "H" => [1, 2, -2, -2, 0, 0, 0, 0],
        "W" => [1, 2, -3, 0, 0, 0, 0, 0],
        "J" => [1, 2, -2, 0, 0, 0, 0, 0],
        _ => return None,
    }))
}

fn factor(tok: &str) -> Option<Dim> {
    let (base, exp) = match tok.find('^') {
        Some(i) => (&tok[..i], tok[i + 1..].parse::<i32>().ok()?),
        None => {
            let split = tok.find(|c: char| c.is_ascii_digit() || c == '-').filter(|&i| i > 0);
            match split {
                Some(i) => (&tok[..i], tok[i..].parse::<i32>().ok()?),
                None => (tok, 1),
            }
        }
    };
    symbol(base)?.scale(exp)
}

fn product(s: &str) -> Option<Dim> {
    let s = s.trim().trim_start_matches('(').trim_end_matches(')');
    let mut d = Dim::default();
    for tok in s.split_whitespace() {
        d = d.add(factor(tok)?, 1)?;
    }
    Some(d)
}

/// Parses a unit string; `None` when it cannot be expressed in SI base units.
pub fn parse(unit: &str) -> Option<Dim> {
    match unit.split_once('/') {
        Some((num, den)) => {
            if den.contains('/') {
                return None;
            }
            product(num)?.add(product(den)?, -1)
        }
        None => product(unit),
    }
}

/// A display unit (name, factor) for a unit, e.g. millimetres for lengths.
pub fn display_unit(unit: &str) -> Option<(&'static str, f64)> {
    match unit {
        "m" => Some(("mm", 1000.0)),
        "m/s" => Some(("mm/s", 1000.0)),
        "m s" => Some(("mm s", 1000.0)),
        "rad/s" => Some(("Hz", 1.0 / (2.0 * std::f64::consts::PI))),
        "kN" => None,
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_of_the_models() {
        assert_eq!(parse("m/s2"), Some(Dim([0, 1, -2, 0, 0, 0, 0, 0])));
        assert_eq!(parse("V s/m"), Some(Dim([1, 1, -2, -1, 0, 0, 0, 0])));
        assert_eq!(parse("1/(s m)"), Some(Dim([0, -1, -1, 0, 0, 0, 0, 0])));
        assert_eq!(parse("V/(m s)"), Some(Dim([1, 1, -4, -1, 0, 0, 0, 0])));
        assert_eq!(parse("N/A2"), Some(Dim([1, 1, -2, -2, 0, 0, 0, 0])));
        assert_eq!(parse("H/m"), Some(Dim([1, 1, -2, -2, 0, 0, 0, 0])));
        assert_eq!(parse("1"), Some(Dim::default()));
        assert_eq!(parse("m^0.5"), None);
        assert_eq!(parse("furlong"), None);
        // exponents past i32 are no SI unit, not a wrapped one
        assert_eq!(parse("m^2147483647 m"), None);
        assert_eq!(parse("m^2147483647 / m^-1"), None);
        assert_eq!(parse("N^1073741825"), None);
        assert_eq!(parse("m^2147483647"), Some(Dim([0, 2147483647, 0, 0, 0, 0, 0, 0])));
    }
}
