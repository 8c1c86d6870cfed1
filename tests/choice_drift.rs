//! The codes of a choice cannot drift from what the FMU computes: a copy of the crate whose
//! variables.toml lists the items of `DraftGearModel` in the other order builds, declares
//! the other codes, and computes for each item, by name, bit for bit what this build
//! computes for it (docs/model.md §6: the choices are generated from variables.toml).
//!
//! The copy builds in its own target directory under target/tmp (its dependencies once,
//! then only the crate).

mod common;
#[path = "choice_drift/probe.rs"]
mod probe;

use coupler_draft_gear::choices::DraftGearModel;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// variables.toml with the items of `enumeration` in reverse order.
fn reversed_items(toml: &str, enumeration: &str) -> String {
    let header = format!("name = \"{enumeration}\"");
    let start = toml.find(&header).expect("the enumeration") + header.len();
    let open = start + toml[start..].find("items = [\n").expect("its items") + "items = [\n".len();
    let close = open + toml[open..].find("]\n").expect("their end");
    // One item per line, each `[name, description],`.
    let items: Vec<&str> = toml[open..close].lines().filter(|l| l.trim_start().starts_with('[')).collect();
    assert!(items.len() > 1, "{enumeration}: nothing to reorder");
    let reversed: String = items.iter().rev().map(|l| format!("{l}\n")).collect();
    format!("{}{reversed}{}", &toml[..open], &toml[close..])
}

/// name -> (code, history) of a probe report.
fn parse(report: &str) -> BTreeMap<String, (i32, String)> {
    report
        .lines()
        .map(|line| {
            let mut words = line.splitn(3, ' ');
            let name = words.next().unwrap().to_string();
            let code = words.next().unwrap().parse().unwrap();
            (name, (code, words.next().unwrap().to_string()))
        })
        .collect()
}

#[test]
fn reordering_a_choice_in_variables_toml_changes_its_codes_and_not_its_laws() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let work = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("choice-drift");
    let copy = work.join("crate");
    let _ = std::fs::remove_dir_all(&copy);
    for dir in ["build", "src", "resources", "modelDescription"] {
        copy_dir(&root.join(dir), &copy.join(dir));
    }
    copy_dir(&root.join("tests/common"), &copy.join("examples/common"));
    std::fs::copy(root.join("tests/choice_drift/probe.rs"), copy.join("examples/probe.rs")).unwrap();
    std::fs::copy(root.join("Cargo.lock"), copy.join("Cargo.lock")).unwrap();
    // The copy alone: no workspace members, no benchmarks, only the dev-dependency on itself.
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let manifest: String = manifest
        .split("\n[[bench]]")
        .next()
        .unwrap()
        .replace("members = [\".\", \"xtask\"]", "members = [\".\"]")
        .lines()
        .filter(|l| !l.starts_with("criterion"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(
        copy.join("Cargo.toml"),
        manifest + "\n[[example]]\nname = \"probe\"\npath = \"examples/main.rs\"\n",
    )
    .unwrap();
    std::fs::write(
        copy.join("examples/main.rs"),
        "mod common;\nmod probe;\nfn main() {\n    print!(\"{}\", probe::report());\n}\n",
    )
    .unwrap();
    let toml = std::fs::read_to_string(root.join("modelDescription/variables.toml")).unwrap();
    std::fs::write(copy.join("modelDescription/variables.toml"), reversed_items(&toml, DraftGearModel::NAME)).unwrap();

    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["run", "--quiet", "--offline", "--example", "probe"])
        .env("CARGO_TARGET_DIR", work.join("target"))
        .current_dir(&copy)
        .output()
        .expect("run cargo");
    assert!(out.status.success(), "the reordered copy failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let reordered = parse(&String::from_utf8(out.stdout).unwrap());
    let here = parse(&probe::report());

    // The same items, declared with other codes ...
    assert_eq!(reordered.keys().collect::<Vec<_>>(), here.keys().collect::<Vec<_>>());
    let n = DraftGearModel::ALL.len() as i32;
    for (name, (code, _)) in &here {
        assert_eq!(reordered[name].0, n + 1 - code, "{name}: the copy declares the reversed order");
    }
    // ... each computing what its name says, and the laws telling apart.
    for (name, (_, history)) in &here {
        assert!(&reordered[name].1 == history, "{name}: the reordered copy computes another law");
    }
    let histories: Vec<&String> = here.values().map(|(_, h)| h).collect();
    assert!(histories.windows(2).all(|w| w[0] != w[1]), "the laws should differ on this cycle");
}
