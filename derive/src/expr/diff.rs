//! Partial and total time derivatives, memoized over the shared graph.

use super::{Graph, Id, Node, Symbol};

impl Graph {
    /// The partial derivative d expr / d sym.
    pub fn partial(&mut self, expr: Id, sym: Id) -> Id {
        let one = self.one();
        let mut d = TimeDerivative::new();
        d.rate(self, sym, one);
        d.of(self, expr)
    }
}

/// The total time derivative along a motion: each symbol's rate is an
/// expression (`d/dt sin psi_j = cos psi_j * psi_dot_j`); symbols without a
/// rate are constant. Known derivatives of whole subexpressions can be seeded,
/// which lets a caller supply structure the chain rule would not find (the
/// derivative of a matrix inverse, say).
///
/// ```
/// use wmr_derive::expr::{Graph, TimeDerivative};
///
/// let mut g = Graph::new();
/// let psi = g.symbol("psi");
/// let w = g.symbol("w");
/// let mut d = TimeDerivative::new();
/// d.rate(&g, psi, w); // psi' = w
/// let s = g.sin(psi);
/// let ds = d.of(&mut g, s);
/// assert_eq!(g.display(ds).to_string(), "w * cos(psi)");
/// let dds = d.of(&mut g, ds); // w has no rate: it is constant
/// assert_eq!(g.display(dds).to_string(), "-w * w * sin(psi)");
/// ```
#[derive(Debug, Default, Clone)]
pub struct TimeDerivative {
    rates: super::hash::Map<Symbol, Id>,
    memo: super::hash::Map<Id, Id>,
}

impl TimeDerivative {
    /// A derivative in which every symbol is constant.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the rate of a symbol node.
    pub fn rate(&mut self, g: &Graph, sym: Id, rate: Id) {
        let s = g.as_symbol(sym).expect("rates are given for symbols");
        self.rates.insert(s, rate);
        self.memo.clear();
    }

    /// Declares the derivative of a subexpression.
    pub fn seed(&mut self, expr: Id, derivative: Id) {
        self.memo.insert(expr, derivative);
    }

    /// d/dt of an expression.
    pub fn of(&mut self, g: &mut Graph, expr: Id) -> Id {
        if let Some(&d) = self.memo.get(&expr) {
            return d;
        }
        let d = match g.node(expr).clone() {
            Node::Const(_) => g.zero(),
            Node::Symbol(s) => match (self.rates.get(&s).copied(), g.definition(s)) {
                (Some(r), _) => r,
                (None, Some(def)) => self.of(g, def),
                (None, None) => g.zero(),
            },
            Node::Sin(s) => match self.rates.get(&s).copied() {
                Some(r) => {
                    let c = g.intern(Node::Cos(s));
                    g.mul(c, r)
                }
                None => g.zero(),
            },
            Node::Cos(s) => match self.rates.get(&s).copied() {
                Some(r) => {
                    let sn = g.intern(Node::Sin(s));
                    let m = g.neg(sn);
                    g.mul(m, r)
                }
                None => g.zero(),
            },
            Node::Sum(ts) => {
                let ds: Vec<Id> = ts.iter().map(|&t| self.of(g, t)).collect();
                g.sum(&ds)
            }
            Node::Product(fs) => {
                let mut terms = Vec::with_capacity(fs.len());
                for k in 0..fs.len() {
                    let dk = self.of(g, fs[k]);
                    if g.as_const(dk) == Some(0.0) {
                        continue;
                    }
                    let mut factors: Vec<Id> = fs
                        .iter()
                        .enumerate()
                        .filter(|&(l, _)| l != k)
                        .map(|(_, &f)| f)
                        .collect();
                    factors.push(dk);
                    terms.push(g.product(&factors));
                }
                g.sum(&terms)
            }
            Node::Recip(x) => {
                // d(1/x) = -x' (1/x)^2
                let dx = self.of(g, x);
                let m = g.constant(-1.0);
                g.product(&[m, dx, expr, expr])
            }
        };
        self.memo.insert(expr, d);
        d
    }
}
