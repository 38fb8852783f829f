//! Operation counts of the generated code: how they grow with the number of wheel units,
//! and the budgets of single functions of the bundled vehicles (`BUDGETS`).

mod common;

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;

use common::root;
use wmr_codegen::{FunctionStats, Module};
use wmr_derive::Vehicle;

/// Operation budgets of generated functions: (vehicle, function, measured total ops).
///
/// Measured at the last change of this table with
/// `cargo run --release -- derive vehicles/paper.toml --stats` (the `total`
/// column; `--stats --json` gives the same counts). The counts are deterministic: the same
/// derivation gives the same number on every machine.
///
/// A function passes with `measured <= ops <= allowed(measured)`, a margin of
/// `MARGIN_PERCENT`: a change elsewhere in the derivation that only reorders terms may cost
/// a few operations and should not fail here, while a regression of the kind these budgets
/// guard against (a lost common subexpression, a dense solve) costs far more than 2 %. A
/// count below `measured` fails too, so that an improvement becomes the new measured value
/// and the margin stays a margin over the real count rather than widening silently.
const BUDGETS: [(&str, &str, usize); 3] = [
    // 447 before sums shared their coefficients, 423 when its budget was first set.
    ("paper", "inertia_and_c_rates", 394),
    // 923 and 699 when their budgets were first set.
    ("paper", "jacobian_terms", 881),
    ("paper", "platform::jacobian_terms", 669),
];

/// The margin of `BUDGETS` over the measured counts, in percent.
const MARGIN_PERCENT: usize = 2;

/// The most operations a function measured at `measured` may take.
const fn allowed(measured: usize) -> usize {
    measured * (100 + MARGIN_PERCENT) / 100
}

/// The sizes the growth is measured at.
const SIZES: [usize; 5] = [2, 3, 4, 6, 8];

/// A vehicle file of n wheel units on a circle of radius 0.5 m.
///
/// The angular offset and the small per-unit variations of trail, radius and masses keep
/// every coordinate generic, so no size gains from zeros or coincidences the others lack.
/// The independent set theta_1, theta_2, psi_2 is regular for every n (the validator checks).
fn circle_vehicle(n: usize) -> String {
    let mut s = String::new();
    writeln!(s, "description = \"{n} wheel units on a circle\"").unwrap();
    writeln!(s, "independent = [\"theta_1\", \"theta_2\", \"psi_2\"]").unwrap();
    writeln!(s, "\n[platform]\nmass = 8.0\nmass_centre = [0.03, -0.01]").unwrap();
    writeln!(
        s,
        "inertia = [[0.5, 0.0, 0.01], [0.0, 0.6, 0.0], [0.01, 0.0, 1.0]]"
    )
    .unwrap();
    for i in 0..n {
        let phi = 2.0 * PI * i as f64 / n as f64 + 0.3;
        let k = i as f64;
        writeln!(s, "\n[[unit]]\nname = \"unit_{}\"", i + 1).unwrap();
        writeln!(s, "axis = [{:.6}, {:.6}]", 0.5 * phi.cos(), 0.5 * phi.sin()).unwrap();
        writeln!(s, "trail = {:.4}", 0.05 + 0.001 * k).unwrap();
        writeln!(s, "radius = {:.4}", 0.1 + 0.002 * k).unwrap();
        writeln!(s, "drive_damping = 0.01\nsteer_damping = 0.02").unwrap();
        writeln!(
            s,
            "link = {{ mass = {:.3}, mass_centre = [-0.02, 0.003], inertia = [[0.001, 0.0, 0.0], [0.0, 0.0012, 0.0], [0.0, 0.0, 0.0011]] }}",
            0.5 + 0.01 * k
        )
        .unwrap();
        writeln!(
            s,
            "wheel = {{ mass = {:.3}, axial_inertia = 0.005, diametral_inertia = 0.0025 }}",
            1.0 + 0.02 * k
        )
        .unwrap();
    }
    s
}

/// Derives and emits the circle vehicle of n units.
fn module(n: usize) -> Module {
    let text = circle_vehicle(n);
    let name = format!("circle{n}");
    let file = PathBuf::from(format!("{name}.toml"));
    let vehicle = Vehicle::from_toml(&text, &file, &name).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(vehicle.n(), n);
    wmr_codegen::Config::new()
        .emit(&vehicle, &text)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Least-squares fit `ops(n) = a + b n + c n^2` over `SIZES`, and the share of the quadratic
/// part `c n^2` in the ops at the largest size (negative: growth slowing down).
fn quadratic_fit(ops: &[f64]) -> (nalgebra::Vector3<f64>, f64) {
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for (k, &n) in SIZES.iter().enumerate() {
        let n = n as f64;
        let basis = nalgebra::Vector3::new(1.0, n, n * n);
        normal += basis * basis.transpose();
        rhs += basis * ops[k];
    }
    let fit = normal
        .lu()
        .solve(&rhs)
        .expect("five distinct sizes determine a quadratic");
    let n_max = *SIZES.last().unwrap() as f64;
    (fit, fit[2] * n_max * n_max / ops[ops.len() - 1])
}

/// The total op count of a named function.
fn total(functions: &[FunctionStats], name: &str) -> usize {
    functions
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("no generated function `{name}`"))
        .ops
        .total()
}

#[test]
fn fused_dynamics_grows_at_most_linearly() {
    let modules: Vec<Module> = SIZES.iter().map(|&n| module(n)).collect();

    // The table: one row per function, one column per size.
    let names: Vec<&str> = modules[0]
        .functions
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    let mut table = format!("{:<22}", "ops (total) / units");
    for n in SIZES {
        write!(table, "{n:>8}").unwrap();
    }
    for name in &names {
        write!(table, "\n{name:<22}").unwrap();
        for m in &modules {
            write!(table, "{:>8}", total(&m.functions, name)).unwrap();
        }
    }
    println!("{table}");
    for (n, m) in SIZES.iter().zip(&modules) {
        let f = m.functions.iter().find(|f| f.name == "dynamics").unwrap();
        println!("dynamics, {n} units: {}", f.ops);
    }

    let ops: Vec<f64> = modules
        .iter()
        .map(|m| total(&m.functions, "dynamics") as f64)
        .collect();
    let per_unit = |k: usize| ops[k] / SIZES[k] as f64;
    // Cost per unit at 8 units within 25 % of that at 4 (ops(8)/8 <= 1.25 ops(4)/4).
    assert!(
        per_unit(4) <= 1.25 * per_unit(2),
        "dynamics: {} ops at 8 units is more than 1.25 x twice the {} at 4",
        ops[4],
        ops[2]
    );
    // Least-squares fit ops(n) = a + b n + c n^2 over the five sizes: linear growth means the
    // quadratic part c n^2 is small against the whole at 8 units. The per-unit increments
    // themselves wobble (150, 123, 148, 128 at the time of writing) because some geometries
    // fold constants that others do not (units on a circle put some at 0 or 1), so they are
    // printed but not compared pairwise; the fit sees through that wobble. A quadratic
    // derivation (a dense J_b^-1, say) would put most of ops(8) into c n^2.
    let increments: Vec<f64> = (1..SIZES.len())
        .map(|k| (ops[k] - ops[k - 1]) / (SIZES[k] - SIZES[k - 1]) as f64)
        .collect();
    println!("dynamics: ops added per unit between consecutive sizes: {increments:?}");
    let (fit, quadratic_share) = quadratic_fit(&ops);
    let n_max = *SIZES.last().unwrap() as f64;
    println!(
        "dynamics: fit {:.1} + {:.1} n + {:.2} n^2; quadratic part at {n_max} units {:.1} %",
        fit[0],
        fit[1],
        fit[2],
        100.0 * quadratic_share
    );
    assert!(
        quadratic_share <= 0.05,
        "dynamics: the quadratic part is {:.1} % of the ops at {n_max} units",
        100.0 * quadratic_share
    );
    // Adding a unit always adds work (its own trigonometry and bodies).
    assert!(increments.iter().all(|d| *d > 0.0), "{increments:?}");
}

#[test]
fn the_jacobian_terms_grow_at_most_linearly() {
    // Each unit's share of I_P and f depends on its own psi_i alone (docs/model.md §13), so
    // the n derivative columns cost about a constant per unit: linear growth, like dynamics.
    let modules: Vec<Module> = SIZES.iter().map(|&n| module(n)).collect();
    for name in ["jacobian_terms", "platform::jacobian_terms"] {
        let ops: Vec<f64> = modules
            .iter()
            .map(|m| total(&m.functions, name) as f64)
            .collect();
        let (fit, share) = quadratic_fit(&ops);
        println!(
            "{name}: {ops:?}, fit {:.1} + {:.1} n + {:.2} n^2",
            fit[0], fit[1], fit[2]
        );
        assert!(
            share <= 0.05,
            "{name}: the quadratic part is {:.1} %",
            100.0 * share
        );
    }
}

#[test]
fn bundled_functions_fit_their_budgets() {
    let mut modules: Vec<(&str, Module)> = Vec::new();
    for &(vehicle, name, measured) in &BUDGETS {
        if !modules.iter().any(|(v, _)| *v == vehicle) {
            let path = root().join(format!("vehicles/{vehicle}.toml"));
            let m = wmr_codegen::emit_file(&path).unwrap_or_else(|e| panic!("{e}"));
            modules.push((vehicle, m));
        }
        let m = &modules.iter().find(|(v, _)| *v == vehicle).unwrap().1;
        let ops = total(&m.functions, name);
        let limit = allowed(measured);
        println!("{vehicle}'s {name}: {ops} operations (measured {measured}, allowed {limit})");
        assert!(
            ops <= limit,
            "{vehicle}'s {name} takes {ops} operations, more than {limit} (measured {measured} + {MARGIN_PERCENT} %)"
        );
        assert!(
            ops >= measured,
            "{vehicle}'s {name} takes {ops} operations, fewer than the {measured} measured: \
             set its entry of BUDGETS to {ops}"
        );
    }
}
