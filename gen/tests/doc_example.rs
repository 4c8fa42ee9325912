//! The model-file example in docs/model-files.md generates.

#[test]
fn documented_example_generates() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/model-files.md")).unwrap();
    let start = doc.find("```toml\n").expect("a toml block in docs/model-files.md") + 8;
    let end = start + doc[start..].find("```").unwrap();
    let g = maglev_gen::generate_str("docs/model-files.md", &doc[start..end]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(g.types, vec!["OscPlain".to_string(), "OscDamped".to_string()]);
}
