//! ARCHITECTURE.md stays true: every workspace member and every top-level
//! folder of the project is named in its code map.

#[test]
fn every_workspace_member_and_folder_is_in_the_code_map() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let members = manifest.split("members = [").nth(1).unwrap().split(']').next().unwrap();
    for member in members.split(',').map(|m| m.trim().trim_matches('"')).filter(|m| !m.is_empty() && *m != ".") {
        let named = doc.contains(&format!("`{member}`")) || doc.contains(&format!("`{member}/`"));
        assert!(named, "ARCHITECTURE.md does not name the workspace member `{member}`");
    }
    for folder in ["crates/", "presets/", "msg/", "launch_scripts/", "tests/", "docs/", "examples/"] {
        assert!(root.join(folder).is_dir(), "{folder} is gone; update the code map");
        assert!(doc.contains(&format!("`{folder}`")), "ARCHITECTURE.md does not name `{folder}`");
    }
}
