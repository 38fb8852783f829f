//! The symbolic engine: canonical forms, derivatives against finite
//! differences, evaluation with bound symbols.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr_derive::expr::{Graph, Id, TimeDerivative};

#[test]
fn canonical_forms_identify_equal_expressions() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let z = g.symbol("z");
    let zero = g.zero();
    let one = g.one();
    assert_eq!(g.mul(x, zero), zero, "x * 0 = 0");
    assert_eq!(g.mul(x, one), x, "x * 1 = x");
    assert_eq!(g.add(x, zero), x, "x + 0 = x");
    assert_eq!(g.sub(x, x), zero, "x - x = 0");
    assert_eq!(g.add(x, y), g.add(y, x), "sums are ordered");
    assert_eq!(g.mul(x, y), g.mul(y, x), "products are ordered");
    let xy = g.add(x, y);
    let yz = g.add(y, z);
    assert_eq!(g.add(xy, z), g.add(x, yz), "sums are flattened");
    let xy = g.mul(x, y);
    let yz = g.mul(y, z);
    assert_eq!(g.mul(xy, z), g.mul(x, yz), "products are flattened");
    let two = g.constant(2.0);
    let three = g.constant(3.0);
    let five = g.constant(5.0);
    let a = g.mul(two, x);
    let b = g.mul(three, x);
    assert_eq!(g.add(a, b), g.mul(five, x), "like terms are collected");
    assert_eq!(g.add(two, three), five, "constants fold");
    assert_eq!(
        g.mul(two, three),
        g.constant(6.0),
        "constants fold in products"
    );
    let r = g.div(x, x);
    assert_eq!(r, one, "x / x = 1");
    let before = g.len();
    let _again = g.add(x, y);
    assert_eq!(g.len(), before, "an existing node is not stored twice");
    let n = g.neg(x);
    let nn = g.neg(n);
    assert_eq!(nn, x, "-(-x) = x");
}

/// A random expression over the symbols, with divisions by expressions bounded away from 0.
fn random_expr(g: &mut Graph, syms: &[Id], rng: &mut ChaCha8Rng, depth: u32) -> Id {
    if depth == 0 || rng.gen_bool(0.2) {
        let s = syms[rng.gen_range(0..syms.len())];
        return match rng.gen_range(0..4) {
            0 => s,
            1 => g.sin(s),
            2 => g.cos(s),
            _ => g.constant(rng.gen_range(-2.0..2.0)),
        };
    }
    let a = random_expr(g, syms, rng, depth - 1);
    let b = random_expr(g, syms, rng, depth - 1);
    match rng.gen_range(0..4) {
        0 => g.add(a, b),
        1 => g.sub(a, b),
        2 => g.mul(a, b),
        _ => {
            // a / (2 + b^2) never divides by zero.
            let two = g.constant(2.0);
            let b2 = g.mul(b, b);
            let den = g.add(two, b2);
            g.div(a, den)
        }
    }
}

#[test]
fn derivatives_match_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let mut g = Graph::new();
        let syms: Vec<Id> = (0..3).map(|k| g.symbol(&format!("q{k}"))).collect();
        let e = random_expr(&mut g, &syms, &mut rng, 5);
        let which = rng.gen_range(0..3);
        let d = g.partial(e, syms[which]);
        let at: Vec<f64> = (0..3).map(|_| rng.gen_range(-1.5..1.5)).collect();
        // Central differences: error O(h^2 f''') ~ 1e-8 for h = 1e-4 on O(1) derivatives,
        // round-off O(eps f / h) ~ 1e-12; a 1e-6 bound leaves margin for larger curvature.
        let h = 1e-4;
        let f = |x: &[f64]| g.evaluate(x).get(e);
        let mut p = at.clone();
        p[which] += h;
        let mut m = at.clone();
        m[which] -= h;
        let fd = (f(&p) - f(&m)) / (2.0 * h);
        let exact = g.evaluate(&at).get(d);
        let err = (fd - exact).abs() / (1.0 + exact.abs());
        worst = worst.max(err);
        assert!(
            err < 1e-6,
            "d/dq{which}: exact {exact}, finite difference {fd}"
        );
    }
    println!(
        "200 random expressions: worst derivative error against central differences {worst:.2e}"
    );
}

#[test]
fn total_derivative_follows_the_rates_and_the_bound_symbols() {
    let mut g = Graph::new();
    let p = g.symbol("psi");
    let r = g.symbol("rate");
    let s = g.sin(p);
    let c = g.cos(p);
    // u = sin(psi) * cos(psi) bound, then f = u * rate
    let sc = g.mul(s, c);
    let u = g.bind("u", sc);
    let f = g.mul(u, r);
    // psi moves at rate 2 * rate
    let two = g.constant(2.0);
    let pd = g.mul(two, r);
    let mut d = TimeDerivative::new();
    d.rate(&g, p, pd);
    let df = d.of(&mut g, f);
    for &(psi, rate) in &[(0.3, 1.5), (-2.0, 0.7), (1.2, -3.0)] {
        let v = g.evaluate(&[psi, rate]);
        let expected = (psi.cos().powi(2) - psi.sin().powi(2)) * 2.0 * rate * rate;
        assert!((v.get(df) - expected).abs() < 1e-14 * (1.0 + expected.abs()));
        assert!(
            (v.get(u) - psi.sin() * psi.cos()).abs() < 1e-15,
            "bound symbols take their definitions"
        );
    }
    // A seeded derivative overrides the chain rule.
    let mut d2 = TimeDerivative::new();
    let seven = g.constant(7.0);
    d2.rate(&g, u, seven);
    let df2 = d2.of(&mut g, f);
    assert_eq!(g.evaluate(&[0.1, 2.0]).get(df2), 14.0);
}

#[test]
fn sine_squared_beside_cosine_squared_folds() {
    let mut g = Graph::new();
    let p = g.symbol("psi");
    let x = g.symbol("x");
    let s = g.sin(p);
    let c = g.cos(p);
    let three = g.constant(3.0);
    let two = g.constant(2.0);
    let ccx = g.product(&[three, c, c, x]);
    let ssx = g.product(&[two, s, s, x]);
    let folded = g.add(ccx, ssx);
    // 3 c^2 x + 2 s^2 x = 2 x + c^2 x
    let cc = g.product(&[c, c, x]);
    let tx = g.mul(two, x);
    assert_eq!(folded, g.add(tx, cc));
    let ss = g.mul(s, s);
    let cc1 = g.mul(c, c);
    let one = g.one();
    assert_eq!(g.add(ss, cc1), one, "sin^2 + cos^2 = 1");
    let v = g.evaluate(&[0.7, 1.3]);
    let expected = 3.0 * 0.7f64.cos().powi(2) * 1.3 + 2.0 * 0.7f64.sin().powi(2) * 1.3;
    assert!((v.get(folded) - expected).abs() < 1e-15);
}
