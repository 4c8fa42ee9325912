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

/// The physical quantity of a unit (the `quantity` attribute of its type),
/// by its dimension in SI base units, so that `N m/s` reads as a power as
/// `W` does and `V s` as a magnetic flux; `None` for dimensions no single quantity owns (gains,
/// pure numbers, `1/s`, which is a rate as often as a frequency; Hz is
/// written as a frequency).
pub fn quantity(unit: &str) -> Option<&'static str> {
    let d = parse(unit)?.0;
    if unit.trim() == "Hz" {
        return Some("Frequency");
    }
    // kg m s A K mol cd rad
    Some(match d {
        [0, 1, 0, 0, 0, 0, 0, 0] => "Length",
        [0, 0, 1, 0, 0, 0, 0, 0] => "Time",
        [1, 0, 0, 0, 0, 0, 0, 0] => "Mass",
        [0, 0, 0, 1, 0, 0, 0, 0] => "ElectricCurrent",
        [0, 0, 0, 0, 1, 0, 0, 0] => "ThermodynamicTemperature",
        [0, 0, 0, 0, 0, 0, 0, 1] => "Angle",
        [0, 1, -1, 0, 0, 0, 0, 0] => "Velocity",
        [0, 1, -2, 0, 0, 0, 0, 0] => "Acceleration",
        [0, 0, -1, 0, 0, 0, 0, 1] => "AngularVelocity",
        [1, 1, -2, 0, 0, 0, 0, 0] => "Force",
        [1, 2, -3, -1, 0, 0, 0, 0] => "ElectricPotential",
        [1, 2, -3, -2, 0, 0, 0, 0] => "Resistance",
        [1, 2, -2, -2, 0, 0, 0, 0] => "Inductance",
        [1, 2, -2, -1, 0, 0, 0, 0] => "MagneticFlux",
        [1, 0, -2, -1, 0, 0, 0, 0] => "MagneticFluxDensity",
        [1, 2, -3, 0, 0, 0, 0, 0] => "Power",
        [1, 2, -2, 0, 0, 0, 0, 0] => "Energy",
        [1, -1, -2, 0, 0, 0, 0, 0] => "Pressure",
        _ => return None,
    })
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

    /// Each quantity by a unit written two ways (the second in base units), and
    /// the dimensions no quantity owns.
    #[test]
    fn quantities_by_dimension() {
        for (a, b, q) in [
            ("m", "m", "Length"),
            ("m/s", "m s^-1", "Velocity"),
            ("m/s2", "m/(s s)", "Acceleration"),
            ("N", "kg m/s2", "Force"),
            ("V", "W/A", "ElectricPotential"),
            ("Ohm", "V/A", "Resistance"),
            ("H", "Ohm s", "Inductance"),
            ("V s", "kg m2/(s2 A)", "MagneticFlux"),
            ("W", "N m/s", "Power"),
            ("J", "N m", "Energy"),
            ("rad/s", "rad s^-1", "AngularVelocity"),
            ("A", "A", "ElectricCurrent"),
            ("s", "s", "Time"),
            ("kg", "kg", "Mass"),
        ] {
            assert_eq!(quantity(a), Some(q), "{a}");
            assert_eq!(quantity(b), Some(q), "{b}");
        }
        assert_eq!(quantity("Hz"), Some("Frequency"));
        for none in ["1", "1/s", "V/m", "V s/m", "furlong", "N/A2"] {
            assert_eq!(quantity(none), None, "{none}");
        }
    }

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
