//! `wmr derive`: statistics as JSON and as a table, the emitted source, and bad vehicle files.

mod common;

use std::path::PathBuf;

use common::{paper_text, root, scratch, wmr};
use serde_json::Value;

/// What `wmr_codegen::emit_file` gives for the paper vehicle.
fn paper_module() -> wmr_codegen::Module {
    wmr_codegen::emit_file(root().join("vehicles/paper.toml")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn stats_json_has_every_function_with_its_op_counts() {
    let out = wmr(&["derive", "vehicles/paper.toml", "--stats", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let object = json.as_object().expect("a JSON object");
    let module = paper_module();
    assert!(!module.functions.is_empty());
    for f in &module.functions {
        let entry = &object[&f.name];
        let o = &f.ops;
        for (key, expected) in [
            ("add", o.add),
            ("mul", o.mul),
            ("div", o.div),
            ("sqrt", o.sqrt),
            ("sin_cos", o.sin_cos),
            ("total", o.total()),
        ] {
            assert_eq!(
                entry[key].as_u64(),
                Some(expected as u64),
                "{}.{key} in {entry}",
                f.name
            );
        }
    }
    for key in ["derive_seconds", "emit_seconds"] {
        let t = object[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing"));
        assert!(t > 0.0 && t.is_finite(), "{key} = {t}");
    }
    assert_eq!(object.len(), module.functions.len() + 2, "{json}");
}

#[test]
fn stats_table_has_a_row_per_function() {
    let out = wmr(&["derive", "vehicles/paper.toml", "--stats"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    let module = paper_module();
    for f in &module.functions {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(f.name.as_str()))
            .unwrap_or_else(|| panic!("no row for {} in\n{text}", f.name));
        let numbers: Vec<usize> = row
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().expect("a count"))
            .collect();
        let o = &f.ops;
        assert_eq!(
            numbers,
            [o.add, o.mul, o.div, o.sqrt, o.sin_cos, o.total()],
            "{row}"
        );
    }
    assert!(
        text.contains("derivation") && text.contains("emission"),
        "{text}"
    );
}

#[test]
fn emit_rust_prints_the_generated_module() {
    let out = wmr(&["derive", "paper", "--emit", "rust"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    assert_eq!(text, paper_module().source);
}

#[test]
fn emit_c_writes_header_and_source_of_several_vehicles_into_one_folder() {
    let dir = std::env::temp_dir().join(format!("wmr-derive-c-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out_dir = dir.to_str().expect("a UTF-8 temporary path");
    for vehicle in ["vehicles/paper.toml", "tricycle"] {
        let out = wmr(&["derive", vehicle, "--emit", "c", "--out", out_dir]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let paper = wmr_codegen::Config::new()
        .emit_c_file(root().join("vehicles/paper.toml"))
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("paper.h")).unwrap(),
        paper.header
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("paper.c")).unwrap(),
        paper.source
    );
    for f in ["tricycle.h", "tricycle.c"] {
        assert!(dir.join(f).exists(), "{f} beside paper's files");
    }
    let missing = wmr(&["derive", "paper", "--emit", "c"]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("--out"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_broken_vehicle_file_names_its_field_and_line() {
    let dir = scratch("derive-cli");
    let good = paper_text();
    // The second unit's radius becomes 0.
    let mut seen = 0;
    let mut line = 0;
    let broken: Vec<String> = good
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if l.starts_with("radius") {
                seen += 1;
                if seen == 2 {
                    line = k + 1;
                    return "radius = 0.0".to_string();
                }
            }
            l.to_string()
        })
        .collect();
    assert!(line > 0, "paper.toml has no second radius");
    let path: PathBuf = dir.join("broken.toml");
    std::fs::write(&path, broken.join("\n")).expect("write the broken file");

    let out = wmr(&["derive", path.to_str().expect("UTF-8 path"), "--stats"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("broken.toml"), "{err}");
    assert!(err.contains("unit[1].radius"), "{err}");
    assert!(
        err.contains(&format!(":{line}")),
        "line {line} not in {err}"
    );
}

#[test]
fn an_unknown_vehicle_is_an_error() {
    let out = wmr(&["derive", "no-such-vehicle.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such-vehicle.toml"), "{err}");
}

#[test]
fn a_keyword_stem_is_refused_with_the_way_out_and_nothing_written() {
    let dir = scratch("derive-keyword");
    let path = dir.join("type.toml");
    std::fs::copy(root().join("vehicles/paper.toml"), &path).expect("copy paper.toml");
    let out_dir = dir.join("c");
    let file = path.to_str().expect("UTF-8 path");
    for args in [
        vec!["derive", file, "--stats"],
        vec![
            "derive",
            file,
            "--emit",
            "c",
            "--out",
            out_dir.to_str().unwrap(),
        ],
    ] {
        let out = wmr(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(out.stdout.is_empty());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("{file}: field `name`"))
                && err.contains("`type` is a Rust keyword")
                && err.contains("add `name = \"type_vehicle\"`"),
            "{err}"
        );
    }
    assert!(!out_dir.exists(), "nothing is written");
    let _ = std::fs::remove_dir_all(&dir);
}
