//! Parsing, derivation and code emission of every bundled vehicle (`<vehicle>/derive/codegen`).

use std::path::PathBuf;
use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, Criterion};

/// The bundled vehicle files, `vehicles/*.toml`, sorted by name.
fn vehicle_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vehicles");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("the vehicles folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn derive(c: &mut Criterion) {
    for path in vehicle_files() {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("a file name")
            .to_string();
        let mut group = c.benchmark_group(format!("{name}/derive"));
        group.sample_size(10);
        group.bench_function("codegen", |b| {
            b.iter(|| wmr_codegen::emit_file(black_box(&path)).expect("a valid vehicle"))
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = derive
}
criterion_main!(benches);
