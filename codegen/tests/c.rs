//! The emitted C: a reviewed snapshot of the paper vehicle, deterministic emission, the
//! Rust module's op counts, and every bundled vehicle compiling warning-free with the
//! system C compiler, several vehicles in one folder and one program.

mod common;

use common::{vehicle, vehicle_files};
use std::path::Path;
use std::process::Command;

#[test]
fn emitted_c_of_the_paper_vehicle() {
    let m = wmr_codegen::Config::new()
        .emit_c_file(vehicle("paper"))
        .unwrap();
    println!(
        "paper.h: {} bytes, {} lines; paper.c: {} bytes, {} lines",
        m.header.len(),
        m.header.lines().count(),
        m.source.len(),
        m.source.lines().count()
    );
    insta::assert_snapshot!("paper_c", format!("{}\n{}", m.header, m.source));
}

#[test]
fn c_emission_is_deterministic_and_counts_the_rust_operations() {
    for f in vehicle_files() {
        let a = wmr_codegen::Config::new().emit_c_file(&f).unwrap();
        let b = wmr_codegen::Config::new().emit_c_file(&f).unwrap();
        assert_eq!(a, b, "{}: two runs differ", f.display());
        let rust = wmr_codegen::emit_file(&f).unwrap();
        assert_eq!(a.functions, rust.functions, "{}", f.display());
    }
}

/// `cc <args>` in `dir`; panics with the compiler's output unless it succeeds silently.
fn cc(dir: &Path, args: &[&str]) {
    let out = Command::new("cc")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("a C compiler `cc` on the PATH");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.trim().is_empty(),
        "cc {}: {}\n{stderr}",
        args.join(" "),
        out.status
    );
}

#[test]
fn every_vehicle_compiles_warning_free_as_c99_and_links_into_one_program() {
    let dir = std::env::temp_dir().join(format!("wmr-codegen-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut compiles = vec![];
    let mut main = String::new();
    let mut calls = String::new();
    for f in vehicle_files() {
        let m = wmr_codegen::Config::new().emit_c_file(&f).unwrap();
        let [h, c] = wmr_codegen::write_c(&m, &dir).unwrap();
        assert!(h.ends_with(format!("{}.h", m.name)) && c.exists());
        // The .c includes only its own header and <math.h>.
        let includes: Vec<&str> = m
            .source
            .lines()
            .filter(|l| l.starts_with("#include"))
            .collect();
        assert_eq!(
            includes,
            [
                format!("#include \"{}.h\"", m.name).as_str(),
                "#include <math.h>"
            ]
        );
        let c_name = format!("{}.c", m.name);
        let o_name = format!("{}.o", m.name);
        // The vehicles compile side by side: each is a separate compiler process.
        let d = dir.clone();
        compiles.push(std::thread::spawn(move || {
            cc(
                &d,
                &[
                    "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-c", &c_name, "-o", &o_name,
                ],
            );
            o_name
        }));
        main += &format!("#include \"{}.h\"\n", m.name);
        let n = m
            .header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("#define WMR_{}_UNITS ", m.name.to_uppercase())));
        let n: usize = n
            .expect("the header defines the number of units")
            .parse()
            .unwrap();
        calls += &format!(
            "    {{ double psi[{n}] = {{0}}; double rates[3] = {{1, 2, 3}}; double q[{}], i[9], c[3]; /* Q: 2n x 3 */\n      \
             fails |= wmr_{}_platform_dynamics(psi, rates, q, i, c); }}\n",
            6 * n,
            m.name
        );
    }
    let objects: Vec<String> = compiles
        .into_iter()
        .map(|c| c.join().expect("every vehicle compiles"))
        .collect();
    main += "\nint main(void)\n{\n    int fails = 0;\n";
    main += &calls;
    main += "    return fails;\n}\n";
    std::fs::write(dir.join("main.c"), main).unwrap();
    let mut args = vec!["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "main.c"];
    args.extend(objects.iter().map(String::as_str));
    args.extend(["-lm", "-o", "main"]);
    cc(&dir, &args);
    let status = Command::new(dir.join("main")).status().unwrap();
    assert!(status.success(), "every platform function returns 0");
    std::fs::remove_dir_all(&dir).unwrap();
}
