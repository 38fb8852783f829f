//! Numeric evaluation of a graph, for tests and for checking a derivation.

use super::{Graph, Id, Node};

/// The value of every node of a graph at one assignment of its symbols.
#[derive(Debug, Clone)]
pub struct Values(Vec<f64>);

impl Values {
    /// The value of a node.
    pub fn get(&self, id: Id) -> f64 {
        self.0[id.index()]
    }
}

impl Graph {
    /// Evaluates every node, with `inputs[k]` the value of the k-th input
    /// symbol; bound symbols take their definitions' values.
    pub fn evaluate(&self, inputs: &[f64]) -> Values {
        let mut symbols = vec![f64::NAN; self.symbol_count()];
        let mut given = inputs.iter();
        for s in self.inputs() {
            symbols[s.index()] = *given.next().expect("one value per input symbol");
        }
        assert!(given.next().is_none(), "one value per input symbol");
        let mut v = Vec::with_capacity(self.len());
        for node in &self.nodes {
            let x = match node {
                Node::Const(bits) => f64::from_bits(*bits),
                Node::Symbol(s) => match self.definition(*s) {
                    Some(d) => v[d.index()],
                    None => symbols[s.index()],
                },
                Node::Sin(s) => symbols[s.index()].sin(),
                Node::Cos(s) => symbols[s.index()].cos(),
                Node::Sum(ts) => ts.iter().map(|t| v[t.index()]).sum(),
                Node::Product(fs) => fs.iter().map(|f| v[f.index()]).product(),
                Node::Recip(x) => 1.0 / v[x.index()],
            };
            v.push(x);
        }
        Values(v)
    }
}
