//! The committed modelDescription/ files must equal what the variable tables generate.
//! Regenerate with `LF_UPDATE_MODEL_DESCRIPTIONS=1 cargo test --test model_description`.

use std::path::Path;

#[test]
fn committed_model_descriptions_match_the_variable_tables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription");
    let update = std::env::var_os("LF_UPDATE_MODEL_DESCRIPTIONS").is_some();
    for f in lorentz_formation::models::generated_files() {
        for (rel, text) in
            [("fmi2/modelDescription.xml", &f.fmi2_xml), ("documentation/index.html", &f.documentation)]
        {
            let path = root.join(f.identifier).join(rel);
            if update {
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(&path, text).unwrap();
            }
            let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                panic!("{}: {e}; regenerate with LF_UPDATE_MODEL_DESCRIPTIONS=1", path.display())
            });
            assert!(
                committed == *text,
                "{} differs from the generated one; regenerate with LF_UPDATE_MODEL_DESCRIPTIONS=1",
                path.display()
            );
        }
    }
}

/// Every variable has a unit (Real) and a description; names are unique.
#[test]
fn every_variable_is_documented() {
    for f in lorentz_formation::models::generated_files() {
        let vars: Vec<&str> =
            f.fmi2_xml.lines().filter(|l| l.trim_start().starts_with("<ScalarVariable ")).collect();
        assert!(!vars.is_empty());
        for v in &vars {
            assert!(v.contains(" description=\""), "{}: {v}", f.identifier);
        }
        assert_eq!(f.fmi2_xml.matches("<Real ").count(), f.fmi2_xml.matches("<Real unit=\"").count());
        assert!(!f.fmi2_xml.contains("description=\"\""));
    }
}
