//! The printed text of expressions: infix form, precedence, matrices and listings.

use wmr_derive::expr::{Graph, Mat, TimeDerivative};

#[test]
fn sum_of_a_product_and_a_constant() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let xy = g.mul(x, y);
    let one = g.one();
    let e = g.add(xy, one);
    assert_eq!(g.display(e).to_string(), "x * y + 1");
    assert_eq!(g.display(x).to_string(), "x");
    assert_eq!(g.display(one).to_string(), "1");
}

#[test]
fn subtraction_of_a_difference_keeps_its_parentheses() {
    let mut g = Graph::new();
    let a = g.symbol("a");
    let b = g.symbol("b");
    let c = g.symbol("c");
    let bc = g.sub(b, c);
    let e = g.sub(a, bc);
    assert_eq!(g.display(bc).to_string(), "b - c");
    assert_eq!(g.display(e).to_string(), "a - (b - c)");
}

#[test]
fn sum_as_a_factor_is_parenthesized() {
    let mut g = Graph::new();
    let a = g.symbol("a");
    let b = g.symbol("b");
    let ab = g.add(a, b);
    let c = g.symbol("c");
    let e = g.mul(ab, c);
    assert_eq!(g.display(e).to_string(), "(a + b) * c");
    let two = g.constant(2.0);
    let f = g.product(&[two, c, ab]);
    assert_eq!(g.display(f).to_string(), "2 * (a + b) * c");
}

#[test]
fn negation_and_negative_coefficients() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let nx = g.neg(x);
    assert_eq!(g.display(nx).to_string(), "-x");
    let xy = g.mul(x, y);
    let nxy = g.neg(xy);
    assert_eq!(g.display(nxy).to_string(), "-x * y");
    let half = g.constant(0.5);
    let hy = g.mul(half, y);
    let e = g.sub(x, hy);
    assert_eq!(g.display(e).to_string(), "x - 0.5 * y");
    let e = g.sub(nx, hy);
    assert_eq!(g.display(e).to_string(), "-x - 0.5 * y");
    let three = g.constant(3.0);
    let e = g.sub(x, three);
    assert_eq!(g.display(e).to_string(), "x - 3", "-3 is newer than x");
    let m = g.constant(-0.25);
    assert_eq!(g.display(m).to_string(), "-0.25");
}

#[test]
fn division_collects_reciprocals_below_one_bar() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let z = g.symbol("z");
    let e = g.div(x, y);
    assert_eq!(g.display(e).to_string(), "x / y");
    let r = g.recip(x);
    assert_eq!(g.display(r).to_string(), "1 / x");
    let e = g.div(e, z);
    assert_eq!(g.display(e).to_string(), "x / (y * z)");
    let yz = g.add(y, z);
    let e = g.div(x, yz);
    assert_eq!(g.display(e).to_string(), "x / (y + z)");
    let xy = g.mul(x, y);
    let e = g.div(z, xy);
    assert_eq!(g.display(e).to_string(), "z / (x * y)");
    let nx = g.neg(x);
    let e = g.recip(nx);
    assert_eq!(g.display(e).to_string(), "1 / (-x)");
    let two = g.constant(-2.0);
    let e = g.div(two, y);
    assert_eq!(g.display(e).to_string(), "-2 / y");
}

#[test]
fn functions_repeated_factors_and_exact_constants() {
    let mut g = Graph::new();
    let psi = g.symbol("psi");
    let s = g.sin(psi);
    let c = g.cos(psi);
    let e = g.product(&[c, s, c]);
    assert_eq!(g.display(e).to_string(), "sin(psi) * cos(psi) * cos(psi)");
    let a = g.constant(0.1);
    let b = g.constant(0.2);
    let e = g.add(a, b);
    assert_eq!(g.display(e).to_string(), "0.30000000000000004");
    let k = g.constant(1e-7);
    let e = g.mul(k, psi);
    assert_eq!(g.display(e).to_string(), "0.0000001 * psi");
}

#[test]
fn bound_symbols_print_by_name() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let xy = g.add(x, y);
    let s = g.bind("s", xy);
    let e = g.mul(s, s);
    assert_eq!(g.display(e).to_string(), "s * s");
}

#[test]
fn time_derivative_prints_the_chain_rule() {
    let mut g = Graph::new();
    let psi = g.symbol("psi");
    let w = g.symbol("w");
    let mut d = TimeDerivative::new();
    d.rate(&g, psi, w);
    let s = g.sin(psi);
    let c = g.cos(psi);
    let ds = d.of(&mut g, s);
    let dc = d.of(&mut g, c);
    assert_eq!(g.display(ds).to_string(), "w * cos(psi)");
    assert_eq!(g.display(dc).to_string(), "-w * sin(psi)");
}

/// x, y, z, w, then `x + y` used by two products.
fn shared_graph() -> (Graph, [wmr_derive::expr::Id; 3]) {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let z = g.symbol("z");
    let w = g.symbol("w");
    let s = g.add(x, y);
    let r1 = g.mul(s, z);
    let r2 = g.mul(s, w);
    (g, [s, r1, r2])
}

#[test]
fn dump_lists_a_shared_subexpression_once() {
    let (g, [s, r1, r2]) = shared_graph();
    assert_eq!(s.index(), 5, "x, y, z, w, the constant 1, then x + y");
    assert_eq!(
        g.dump(&[r1, r2]),
        "%5 = x + y\nout[0] = z * %5\nout[1] = w * %5"
    );
    assert_eq!(g.display(r1).to_string(), "z * (x + y)");
    assert_eq!(g.dump(&[r1]), "out[0] = z * (x + y)", "used once: inline");
    assert_eq!(g.dump(&[s, s]), "%5 = x + y\nout[0] = %5\nout[1] = %5");
}

#[test]
fn dump_gives_bound_symbols_their_own_line() {
    let (mut g, [_, r1, _]) = shared_graph();
    let b = g.bind("b", r1);
    let one = g.one();
    let e = g.add(b, one);
    assert_eq!(g.display(e).to_string(), "1 + b");
    assert_eq!(g.dump(&[e]), "b = z * (x + y)\nout[0] = 1 + b");
    assert_eq!(
        g.dump(&[e, r1]),
        "%6 = z * (x + y)\nb = %6\nout[0] = 1 + b\nout[1] = %6"
    );
}

#[test]
fn dump_writes_a_shared_reciprocal_as_a_division() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let xy = g.add(x, y);
    let r = g.recip(xy);
    let a = g.mul(x, r);
    let b = g.mul(y, r);
    assert_eq!(
        r.index(),
        4,
        "x, y, the constant 1, x + y, then 1 / (x + y)"
    );
    assert_eq!(
        g.dump(&[a, b]),
        "%4 = 1 / (x + y)\nout[0] = x * %4\nout[1] = y * %4"
    );
    assert_eq!(g.display(a).to_string(), "x / (x + y)");
}

#[test]
fn matrix_entries_print_row_by_row() {
    let (mut g, [s, r1, r2]) = shared_graph();
    let one = g.one();
    let m = Mat::from_rows(&[vec![one, s], vec![r1, r2]]);
    assert_eq!(
        m.display(&g).to_string(),
        "(0, 0) = 1\n(0, 1) = x + y\n(1, 0) = z * (x + y)\n(1, 1) = w * (x + y)"
    );
    assert_eq!(
        m.dump(&g),
        "%5 = x + y\n(0, 0) = 1\n(0, 1) = %5\n(1, 0) = z * %5\n(1, 1) = w * %5"
    );
}

#[test]
fn derivation_listing_is_deterministic_and_lists_each_node_once() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles/paper.toml");
    let vehicle = wmr_derive::Vehicle::from_file(path).unwrap();
    let first = wmr_derive::mechanics::derive(&vehicle).unwrap();
    let second = wmr_derive::mechanics::derive(&vehicle).unwrap();
    let dump = first.tp_dot.dump(&first.graph);
    assert_eq!(dump, second.tp_dot.dump(&second.graph));
    let mut labels: Vec<&str> = dump
        .lines()
        .map(|l| l.split(" = ").next().unwrap())
        .collect();
    let n = labels.len();
    labels.sort_unstable();
    labels.dedup();
    assert_eq!(labels.len(), n, "a line label repeats in\n{dump}");
    assert!(dump.contains("\n(2, 2) = "), "{dump}");
}
