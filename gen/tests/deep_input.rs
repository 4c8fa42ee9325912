//! Deep and long expressions (issue: ~6,000 nested parentheses, ~1,700
//! nested `sin(`, 23,000-term sums and 100,000 signs overflowed the stack):
//! nesting beyond `parse::MAX_DEPTH` is an error at its file:line:col, and long
//! sums and products are built as balanced trees, so 10^5-deep inputs fail
//! cleanly and 10^6-term sums resolve and differentiate (10^5-term ones also
//! emit), all on the test threads' default stack.

use maglev_gen::{generate_str, tape::tape_models};

/// A one-state model whose equation is `der(q) = <rhs>`.
fn model(rhs: &str) -> String {
    format!(
        "[model]\nname = \"deep\"\ndescription = \"d\"\nsource = \"test\"\n\n[[parameter]]\nname = \"k\"\nvalue = 1.0\nunit = \"1\"\n\n[[state]]\nname = \"q\"\nunit = \"m\"\n\n[dynamics]\nequations = [\"der(q) = {rhs}\"]\n\n[equilibrium]\nvalues = {{ q = \"0\" }}\n"
    )
}

#[test]
fn nesting_beyond_the_limit_is_a_located_error() {
    let n = 100_000;
    let cases = [
        ("parentheses", format!("{}q{}", "(".repeat(n), ")".repeat(n))),
        ("nested calls", format!("{}q{}", "sin(".repeat(n), ")".repeat(n))),
        ("unary minus", format!("{}q", "-".repeat(n))),
        ("power chain", format!("q{}", "^q".repeat(n))),
    ];
    for (what, rhs) in cases {
        let err = tape_models("deep.toml", "deep.toml", &model(&rhs)).unwrap_err().to_string();
        assert!(err.starts_with("deep.toml:16:"), "{what}: {err}");
        assert!(err.contains("nested more than 200 levels"), "{what}: {err}");
    }
    // at the limit itself it still works
    let ok = format!("{}q{}", "(".repeat(150), ")".repeat(150));
    assert!(generate_str("deep.toml", &model(&ok)).is_ok());
}

#[test]
fn a_sum_of_a_million_terms_resolves_and_differentiates() {
    let terms: Vec<String> = (1..=1_000_000).map(|i| format!("{i}*q")).collect();
    let t = tape_models("long.toml", "long.toml", &model(&terms.join(" + "))).unwrap();
    // d/dq of sum i q = sum i = n (n + 1) / 2
    assert_eq!(t[0].jac_v_pattern, vec![(0, 0)]);
    let c = t[0].jac_v.ops.iter().find_map(|o| match o {
        maglev_gen::tape::Op::Const(c) => Some(*c),
        _ => None,
    });
    assert_eq!(c, Some(500_000_500_000.0));
}

#[test]
fn a_sum_of_a_hundred_thousand_terms_and_a_long_product_emit() {
    let sum: Vec<String> = (1..=100_000).map(|i| format!("{i}*q*k")).collect();
    let g = generate_str("long.toml", &model(&sum.join(" - "))).unwrap();
    assert!(g.code.contains("pub struct Deep"));
    // (a product's third derivative has O(n log^3 n) nodes: 10^4 factors)
    let product: Vec<String> = (1..=10_000).map(|i| format!("(q + {i})")).collect();
    let g = generate_str("long.toml", &model(&product.join(" * "))).unwrap();
    assert!(g.code.contains("pub struct Deep"));
}
