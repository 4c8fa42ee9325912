//! A model's identity (its GUID) is a hash of everything that defines it:
//! every number of every model file the project knows, changed one at a
//! time, changes the GUID of the variant it belongs to; the same file in other
//! words (comments, spacing) keeps it; and a run-time model loaded after
//! another file with a different `[[derived]]`, output, constraint or
//! equilibrium is that file's model, not the first one's.

use maglev::dynamics::model::{At, Model};
use maglev::dynamics::runtime;

fn files() -> Vec<(String, String)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for (name, _, text) in maglev::dynamics::models::FILES {
        out.push((name.to_string(), text.to_string()));
    }
    for name in ["delayed_oscillator", "bautin_normal_form", "torus_normal_form"] {
        let p = root.join("tests/data").join(format!("{name}.toml"));
        out.push((name.to_string(), std::fs::read_to_string(p).unwrap()));
    }
    out
}

/// The GUIDs of every variant of a model file's text (`None`: it does not resolve).
fn guids(text: &str) -> Option<Vec<String>> {
    let tapes = maglev_gen::tape::tape_models("m.toml", "m.toml", text).ok()?;
    Some(tapes.into_iter().map(|t| t.guid).collect())
}

/// Byte ranges of the numeric literals of a model file outside comments: a
/// digit that does not continue a name, with its fraction and exponent.
fn literals(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut comment = false;
    let mut quoted = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            comment = false;
            quoted = false;
        }
        if c == b'"' {
            quoted = !quoted;
        }
        if c == b'#' && !quoted {
            comment = true;
        }
        let starts = c.is_ascii_digit()
            && !comment
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
        }
        // a literal ending in a name character is part of a name or unit (`1/s2`)
        if i < b.len() && (b[i].is_ascii_alphabetic() || b[i] == b'_') {
            continue;
        }
        out.push((start, i));
    }
    out
}

#[test]
fn every_number_of_a_model_file_is_part_of_its_identity() {
    let mut changed = 0;
    for (name, text) in files() {
        let before = guids(&text).unwrap_or_else(|| panic!("{name} resolves"));
        let mut seen = std::collections::HashSet::new();
        seen.insert(before.clone());
        let mut in_file = 0;
        for (a, z) in literals(&text) {
            let lit = &text[a..z];
            let Ok(v) = lit.parse::<f64>() else { continue };
            // another value of the same form: the text still parses as TOML and as an expression
            let other = if lit.contains(['.', 'e', 'E']) {
                format!("{:e}", v * 1.5 + 0.25)
            } else {
                (v as u64 + 1).to_string()
            };
            let mutated = format!("{}{other}{}", &text[..a], &text[z..]);
            let Some(after) = guids(&mutated) else { continue };
            let line = text[..a].lines().count();
            assert_eq!(after.len(), before.len(), "{name}:{line}: `{lit}` -> `{other}` changed the variants");
            assert_ne!(after, before, "{name}:{line}: `{lit}` -> `{other}` left every GUID as it was");
            in_file += 1;
        }
        assert!(in_file >= 5, "{name}: only {in_file} numbers changed");
        changed += in_file;
    }
    assert!(changed > 300, "{changed} changes tried");
}

#[test]
fn the_same_model_in_other_words_keeps_its_identity() {
    for (name, text) in files() {
        let before = guids(&text).unwrap();
        let commented =
            format!("# a comment first\n\n{}\n# and last\n", text.replace("\n[", "\n\n# a table follows\n["));
        assert_eq!(guids(&commented).unwrap(), before, "{name}: comments");
        let spaced = text.replace("\nname = ", "\nname   =   ").replace("\nunit = ", "\nunit=");
        assert_eq!(guids(&spaced).unwrap(), before, "{name}: spacing");
    }
}

/// The delayed oscillator with a derived constant `w`, an output, a
/// constraint and its equilibrium, each a text that the variants below change.
fn oscillator(w: &str, out: &str, limit: &str, q0: &str) -> String {
    include_str!("../data/delayed_oscillator.toml")
        .replace(
            "[[state]]\nname = \"q\"",
            &format!(
                "[[derived]]\nname = \"w\"\nexpr = \"{w}\"\nunit = \"1/s\"\n\n\
                 [[output]]\nname = \"y\"\nexpr = \"{out}\"\nunit = \"m\"\n\n\
                 [[constraint]]\nname = \"gap\"\nexpr = \"{limit} - q\"\nmessage = \"q reached the limit\"\n\n\
                 [[state]]\nname = \"q\""
            ),
        )
        .replace("-k*q(t - tau)", "-w*w*q(t - tau)")
        .replace("values = { q = \"0\", v = \"0\" }", &format!("values = {{ q = \"{q0}\", v = \"0\" }}\nnewton = true"))
}

#[test]
fn a_second_file_is_its_own_model_not_the_first_one() {
    let base = ["sqrt(k)", "2*q", "1", "0"];
    let cases: [(usize, &str); 4] = [(0, "3*sqrt(k)"), (1, "3*q"), (2, "2"), (3, "0.001")];
    let first = &runtime::load_str("d1.toml", "d.toml", &oscillator(base[0], base[1], base[2], base[3])).unwrap()[0];
    let at_state = [0.01, 0.02];
    let eval = |m: &dyn Model| {
        let info = m.info();
        let p = info.params.iter().map(|p| p.value).collect::<Vec<_>>();
        let pd = m.pd(&p);
        let n = info.states.len();
        let xd: Vec<f64> = (0..n * info.delays.len()).map(|i| 0.005 * (i + 1) as f64).collect();
        let at = At { t: 0.0, x: &at_state, xd: &xd, u: &[], pd: &pd };
        let mut f = vec![0.0; n];
        m.rhs(at, &mut f);
        let mut y = vec![0.0; info.outputs.len()];
        m.outputs(at, &mut y);
        let mut g = vec![0.0; info.constraints.len()];
        m.constraints(at, &mut g);
        let mut e = vec![0.0; n];
        m.equilibrium(&pd, &[], &mut e);
        (f, y, g, e)
    };
    let (f1, y1, g1, e1) = eval(*first);
    for (k, text) in cases {
        let mut args = base;
        args[k] = text;
        let second =
            &runtime::load_str("d2.toml", "d.toml", &oscillator(args[0], args[1], args[2], args[3])).unwrap()[0];
        assert_ne!(second.info().guid, first.info().guid, "`{}` -> `{text}`: the same GUID", base[k]);
        let (f2, y2, g2, e2) = eval(*second);
        let differs = [f1 != f2, y1 != y2, g1 != g2, e1 != e2];
        assert!(differs[k], "`{}` -> `{text}`: the second model computes what the first does", base[k]);
        // and loading the first text again gives the first model back
        let again =
            &runtime::load_str("d1.toml", "d.toml", &oscillator(base[0], base[1], base[2], base[3])).unwrap()[0];
        assert!(std::ptr::eq(*again, *first), "the first file's model is reused, not rebuilt");
    }
}
