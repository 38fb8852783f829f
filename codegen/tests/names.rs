//! Names and strings of a vehicle file in the generated code: keywords and colliding module
//! names are refused before anything is written, and hostile strings (a description, unit
//! names, comments of the file) reach the Rust only inside string literals and the C only
//! escaped inside comments, so that both still parse and compile.

// Only `vehicle` of the shared helpers is used here.
#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::vehicle;
use quote::ToTokens;
use wmr_codegen::{Config, Error};
use wmr_derive::Vehicle;

/// A fresh empty temporary folder for one test.
fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wmr-codegen-names-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn paper_text() -> String {
    std::fs::read_to_string(vehicle("paper")).unwrap()
}

/// The entries of a folder, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn two_files_of_one_module_name_are_refused_naming_both_before_anything_is_written() {
    let dir = temp_dir("collide");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let a = dir.join("my-robot.toml");
    let b = dir.join("my_robot.toml");
    std::fs::write(&a, paper_text()).unwrap();
    std::fs::write(&b, paper_text()).unwrap();
    let e = Config::new()
        .rerun_if_changed(false)
        .vehicles_in(&dir)
        .c(true)
        .out_dir(&out)
        .generate()
        .unwrap_err();
    match &e {
        Error::Collision {
            name,
            first,
            second,
        } => {
            assert_eq!(name, "my_robot");
            // The folder is read sorted by name: `-` sorts before `_`.
            assert_eq!((first, second), (&a, &b));
        }
        e => panic!("not a collision: {e}"),
    }
    let message = e.to_string();
    assert!(
        message.contains(&a.display().to_string())
            && message.contains(&b.display().to_string())
            && message.contains("`my_robot`")
            && message.contains("rename one file or add `name"),
        "{message}"
    );
    assert!(entries(&out).is_empty(), "written: {:?}", entries(&out));

    // A `name` field collides like a stem does; a file listed twice is named once.
    let c = dir.join("other.toml");
    std::fs::write(&c, format!("name = \"my_robot\"\n{}", paper_text())).unwrap();
    let e = Config::new()
        .rerun_if_changed(false)
        .vehicle(&b)
        .vehicle(&c)
        .out_dir(&out)
        .generate()
        .unwrap_err();
    assert!(
        matches!(&e, Error::Collision { first, second, .. } if *first == b && *second == c),
        "{e}"
    );
    let e = Config::new()
        .rerun_if_changed(false)
        .vehicle(&b)
        .vehicle(dir.join(".").join("my_robot.toml"))
        .out_dir(&out)
        .generate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("listed twice") && e.contains("my_robot.toml"),
        "{e}"
    );
    assert!(entries(&out).is_empty(), "written: {:?}", entries(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_keyword_stem_is_refused_by_generate_naming_the_file_and_the_way_out() {
    let dir = temp_dir("keyword");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for stem in ["type", "fn", "static", "async"] {
        let path = dir.join(format!("{stem}.toml"));
        std::fs::write(&path, paper_text()).unwrap();
        let e = Config::new()
            .rerun_if_changed(false)
            .vehicle(&path)
            .c(true)
            .out_dir(&out)
            .generate()
            .unwrap_err();
        let Error::Vehicle(v) = &e else {
            panic!("not a vehicle error: {e}")
        };
        assert_eq!((&v.file, v.field.as_str()), (&path, "name"));
        let message = e.to_string();
        assert!(
            message.contains(&format!("`{stem}` is a Rust keyword"))
                && message.contains(&format!("add `name = \"{stem}_vehicle\"`")),
            "{message}"
        );
        std::fs::remove_file(&path).unwrap();
    }
    assert!(entries(&out).is_empty(), "written: {:?}", entries(&out));
    // A `Vehicle` built in code is checked too, and nothing is emitted for it.
    let mut v = Vehicle::from_file(vehicle("paper")).unwrap();
    for bad in ["type", "../escape", "Paper"] {
        v.name = bad.into();
        let e = wmr_codegen::Config::new().emit_c(&v).unwrap_err();
        assert!(matches!(&e, Error::Name { name, .. } if name == bad), "{e}");
        let e = wmr_codegen::Config::new().emit(&v, "").unwrap_err();
        assert!(matches!(&e, Error::Name { name, .. } if name == bad), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The string value of the top-level `const NAME: &str` or `[&str; n]` of a parsed module.
fn const_strings(file: &syn::File, name: &str) -> Vec<String> {
    let item = file
        .items
        .iter()
        .find_map(|i| match i {
            syn::Item::Const(c) if c.ident == name => Some(c),
            _ => None,
        })
        .unwrap_or_else(|| panic!("a const {name}"));
    let lit = |e: &syn::Expr| match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Str(s),
            ..
        }) => s.value(),
        e => panic!("{name}: not a string literal: {}", e.to_token_stream()),
    };
    match &*item.expr {
        syn::Expr::Array(a) => a.elems.iter().map(lit).collect(),
        e => vec![lit(e)],
    }
}

/// Checks C text lexically: every comment opened is closed and holds no `/*`, every string
/// or character literal outside comments ends on its line, and `marker` appears in comments
/// only; panics with the offending line.
fn check_c_lexically(what: &str, text: &str, marker: &str) {
    let b = text.as_bytes();
    let mut code = String::new();
    let line = |i: usize| text[..i].matches('\n').count() + 1;
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"/*") {
            let start = i;
            let end = text[i + 2..]
                .find("*/")
                .unwrap_or_else(|| panic!("{what}:{}: a comment is never closed", line(start)));
            let body = &text[i + 2..i + 2 + end];
            assert!(
                !body.contains("/*"),
                "{what}:{}: `/*` within a comment",
                line(start)
            );
            i += 2 + end + 2;
        } else if b[i..].starts_with(b"*/") {
            panic!("{what}:{}: `*/` outside a comment", line(i));
        } else if b[i] == b'"' || b[i] == b'\'' {
            let quote = b[i];
            let start = i;
            i += 1;
            while b[i] != quote {
                assert!(
                    b[i] != b'\n',
                    "{what}:{}: a literal runs over its line",
                    line(start)
                );
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else {
            code.push(char::from(b[i]));
            i += 1;
        }
    }
    assert!(
        !code.contains(marker),
        "{what}: `{marker}` outside comments:\n{code:.2000}"
    );
}

#[test]
fn hostile_strings_of_a_vehicle_file_stay_inside_literals_and_escaped_comments() {
    // A description and unit names with every character that could end a literal, a doc
    // comment or a C comment, open an attribute or a block, or splice a line.
    let description = "HOSTILE */ /* \" \\ \n#[doc = \"x\"] } fn main() {} é ü ∑ ??/";
    let units = [
        "WILD */ nose",
        "WILD \"rear\" \\ left /*",
        "WILD #[cfg(x)] } ??/",
    ];
    // Rust's quoting of these strings is a TOML basic string.
    let toml_string = |s: &str| format!("{s:?}");
    let mut text = std::fs::read_to_string(vehicle("tricycle")).unwrap();
    text = text.replacen(
        "independent = [\"nose.drive\", \"nose.steer\", \"rear_left.drive\"]",
        "independent = [\"theta_1\", \"psi_1\", \"theta_2\"]",
        1,
    );
    let description_line = text.lines().find(|l| l.starts_with("description")).unwrap();
    text = text.replacen(
        description_line,
        &format!("description = {}", toml_string(description)),
        1,
    );
    for (old, new) in ["nose", "rear_left", "rear_right"].iter().zip(units) {
        let from = format!("name = \"{old}\"");
        assert!(text.contains(&from), "{from}");
        text = text.replacen(&from, &format!("name = {}", toml_string(new)), 1);
    }
    // And a comment of the file itself, kept in the module's `SOURCE`.
    text.insert_str(0, "# HOSTILE */ \"# \"## r#\" } ] \\\n");
    // `double` is a keyword of C, not of Rust: every C name carries the prefix `wmr_double_`.
    let v = Vehicle::from_toml(&text, Path::new("double.toml"), "double").unwrap();
    assert_eq!(v.description, description);
    let names: Vec<&str> = v.units.iter().map(|u| u.name.as_str()).collect();
    assert_eq!(names, units);

    let m = wmr_codegen::Config::new().emit(&v, &text).unwrap();
    let file = syn::parse_file(&m.source).expect("the emitted Rust parses");
    assert_eq!(const_strings(&file, "SOURCE"), [text.clone()]);
    assert_eq!(const_strings(&file, "UNIT_NAMES"), units);
    assert_eq!(const_strings(&file, "NAME"), ["double"]);
    // The strings appear nowhere else: not in a doc comment, not as code.
    for item in &file.items {
        let tokens = item.to_token_stream().to_string();
        let is = |name: &str| matches!(item, syn::Item::Const(c) if c.ident == name);
        assert!(!tokens.contains("HOSTILE") || is("SOURCE"), "{tokens:.200}");
        assert!(
            !tokens.contains("WILD") || is("SOURCE") || is("UNIT_NAMES"),
            "{tokens:.200}"
        );
    }

    let c = wmr_codegen::Config::new().emit_c(&v).unwrap();
    check_c_lexically("double.h", &c.header, "WILD");
    check_c_lexically("double.c", &c.source, "WILD");
    assert!(!c.header.contains("HOSTILE") && !c.source.contains("WILD"));
    assert!(
        c.header
            .contains(r#""WILD *\/ nose", "WILD \"rear\" \\ left /\*", "WILD #[cfg(x)] } ??/""#),
        "{}",
        &c.header[..c.header.find("#ifndef").unwrap()]
    );
    let dir = temp_dir("hostile");
    wmr_codegen::write_c(&c, &dir).unwrap();
    let out = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-c", "double.c"])
        .current_dir(&dir)
        .output()
        .expect("a C compiler `cc` on the PATH");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.trim().is_empty(),
        "cc: {}\n{stderr}",
        out.status
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
