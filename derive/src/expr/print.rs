//! Readable text of expressions: infix trees and numbered listings.
//!
//! Sums print their terms in stored order, a negative coefficient as a
//! subtraction; products print their constant first and their reciprocals
//! as one division; sin and cos apply to symbols, so they print as calls.
//! Parentheses appear only where a looser form stands inside a tighter one.

use std::fmt::{self, Display, Formatter, Write};

use super::{Graph, Id, Mat, Node};

/// How tightly a printed form binds: a form inside a tighter context is parenthesized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Atom,
}

/// Writes nodes as infix text; nodes marked in `named` are written as `%k` references.
struct Printer<'a> {
    graph: &'a Graph,
    named: &'a [bool],
}

impl Printer<'_> {
    fn is_named(&self, id: Id) -> bool {
        self.named.get(id.index()).copied().unwrap_or(false)
    }

    fn prec(&self, id: Id) -> Prec {
        match self.graph.node(id) {
            _ if self.is_named(id) => Prec::Atom,
            Node::Sum(_) => Prec::Sum,
            Node::Product(_) | Node::Recip(_) => Prec::Product,
            _ => Prec::Atom,
        }
    }

    /// Writes a node inside a context binding as tightly as `ctx`.
    fn operand(&self, f: &mut dyn Write, id: Id, ctx: Prec) -> fmt::Result {
        if self.is_named(id) {
            write!(f, "%{}", id.index())
        } else if self.prec(id) < ctx {
            f.write_char('(')?;
            self.body(f, id)?;
            f.write_char(')')
        } else {
            self.body(f, id)
        }
    }

    /// Writes a node's own form, without parentheses around it.
    fn body(&self, f: &mut dyn Write, id: Id) -> fmt::Result {
        let g = self.graph;
        match g.node(id) {
            Node::Const(bits) => write!(f, "{}", f64::from_bits(*bits)),
            Node::Symbol(s) => f.write_str(g.symbol_name(*s)),
            Node::Sin(s) => write!(f, "sin({})", g.symbol_name(*s)),
            Node::Cos(s) => write!(f, "cos({})", g.symbol_name(*s)),
            Node::Sum(ts) => {
                for (k, t) in ts.iter().enumerate() {
                    let (c, factors) = match g.node(*t) {
                        _ if self.is_named(*t) => (1.0, std::slice::from_ref(t)),
                        Node::Const(bits) => (f64::from_bits(*bits), &[][..]),
                        Node::Product(fs) => self.coefficient(fs),
                        _ => (1.0, std::slice::from_ref(t)),
                    };
                    match (k, c < 0.0) {
                        (0, true) => f.write_char('-')?,
                        (0, false) => {}
                        (_, true) => f.write_str(" - ")?,
                        (_, false) => f.write_str(" + ")?,
                    }
                    self.term(f, c.abs(), factors)?;
                }
                Ok(())
            }
            Node::Product(fs) => {
                let (c, factors) = self.coefficient(fs);
                if c < 0.0 {
                    f.write_char('-')?;
                }
                self.term(f, c.abs(), factors)
            }
            Node::Recip(x) => {
                f.write_str("1 / ")?;
                self.operand(f, *x, Prec::Atom)
            }
        }
    }

    /// Splits a product's factors into its constant (1 if none) and the rest.
    fn coefficient<'f>(&self, fs: &'f [Id]) -> (f64, &'f [Id]) {
        match fs.first().and_then(|&x| self.graph.as_const(x)) {
            Some(c) => (c, &fs[1..]),
            None => (1.0, fs),
        }
    }

    /// Writes `c * a * b / (x * y)` for a non-negative `c` and factors `a, b, 1/x, 1/y`.
    fn term(&self, f: &mut dyn Write, c: f64, factors: &[Id]) -> fmt::Result {
        let mut numerator = Vec::with_capacity(factors.len());
        let mut denominator = Vec::new();
        for &x in factors {
            match self.graph.node(x) {
                Node::Recip(y) if !self.is_named(x) => denominator.push(*y),
                _ => numerator.push(x),
            }
        }
        let mut sep = "";
        if c != 1.0 || numerator.is_empty() {
            write!(f, "{c}")?;
            sep = " * ";
        }
        for x in numerator {
            f.write_str(sep)?;
            self.operand(f, x, Prec::Product)?;
            sep = " * ";
        }
        match denominator[..] {
            [] => Ok(()),
            [y] => {
                f.write_str(" / ")?;
                self.operand(f, y, Prec::Atom)
            }
            _ => {
                f.write_str(" / (")?;
                for (k, &y) in denominator.iter().enumerate() {
                    if k > 0 {
                        f.write_str(" * ")?;
                    }
                    self.operand(f, y, Prec::Product)?;
                }
                f.write_char(')')
            }
        }
    }
}

/// One expression as infix text, every shared subexpression written out in full: see [`Graph::display`].
#[derive(Debug, Clone, Copy)]
pub struct ExprDisplay<'a> {
    graph: &'a Graph,
    id: Id,
}

impl Display for ExprDisplay<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let p = Printer {
            graph: self.graph,
            named: &[],
        };
        p.operand(f, self.id, Prec::Sum)
    }
}

/// A matrix's entries as infix text, one `(i, j) = ...` line per entry, row by row: see [`Mat::display`].
#[derive(Debug, Clone, Copy)]
pub struct MatDisplay<'a> {
    graph: &'a Graph,
    mat: &'a Mat,
}

impl Display for MatDisplay<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        for i in 0..self.mat.rows() {
            for j in 0..self.mat.cols() {
                if i + j > 0 {
                    f.write_char('\n')?;
                }
                let e = self.mat.get(i, j);
                write!(f, "({i}, {j}) = {}", self.graph.display(e))?;
            }
        }
        Ok(())
    }
}

impl Graph {
    /// The expression at `id` as infix text (a tree: shared subexpressions are repeated).
    pub fn display(&self, id: Id) -> ExprDisplay<'_> {
        ExprDisplay { graph: self, id }
    }

    /// A listing of everything the roots depend on, each node written once:
    /// a node used more than once gets a line `%k = ...` (k its index),
    /// a bound symbol a line `name = ...`, in node order (which is
    /// topological); other nodes are written inline where they are used.
    /// The last lines are `out[r] = ...`, one per root.
    pub fn dump(&self, roots: &[Id]) -> String {
        let labelled: Vec<(String, Id)> = roots
            .iter()
            .enumerate()
            .map(|(r, &id)| (format!("out[{r}]"), id))
            .collect();
        self.listing(&labelled)
    }

    /// The listing of [`Graph::dump`] with the roots' lines labelled by the caller.
    fn listing(&self, roots: &[(String, Id)]) -> String {
        let mut uses = vec![0u32; self.len()];
        let mut reached = vec![false; self.len()];
        let mut stack: Vec<Id> = roots.iter().map(|&(_, id)| id).collect();
        for &id in &stack {
            uses[id.index()] += 1;
        }
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut reached[id.index()], true) {
                continue;
            }
            let definition = self.definition_of(id);
            for &c in self.children(id).iter().chain(&definition) {
                uses[c.index()] += 1;
                stack.push(c);
            }
        }
        let named: Vec<bool> = (0..self.len())
            .map(|k| uses[k] > 1 && !self.children(self.id_at(k)).is_empty())
            .collect();
        let p = Printer {
            graph: self,
            named: &named,
        };
        let mut lines = Vec::new();
        for k in (0..self.len()).filter(|&k| reached[k]) {
            let id = self.id_at(k);
            let mut line = String::new();
            let written = if named[k] {
                write!(line, "%{k} = ").and_then(|()| p.body(&mut line, id))
            } else if let (Some(s), Some(d)) = (self.as_symbol(id), self.definition_of(id)) {
                write!(line, "{} = ", self.symbol_name(s))
                    .and_then(|()| p.operand(&mut line, d, Prec::Sum))
            } else {
                continue;
            };
            written.expect("writing to a String cannot fail");
            lines.push(line);
        }
        for (label, id) in roots {
            let mut line = format!("{label} = ");
            p.operand(&mut line, *id, Prec::Sum)
                .expect("writing to a String cannot fail");
            lines.push(line);
        }
        lines.join("\n")
    }
}

impl Mat {
    /// The entries as infix text, one `(i, j) = ...` line each, row by row.
    pub fn display<'a>(&'a self, graph: &'a Graph) -> MatDisplay<'a> {
        MatDisplay { graph, mat: self }
    }

    /// The entries as a [`Graph::dump`] listing whose last lines are `(i, j) = ...`, row by row.
    pub fn dump(&self, graph: &Graph) -> String {
        let labelled: Vec<(String, Id)> = (0..self.rows())
            .flat_map(|i| (0..self.cols()).map(move |j| (i, j)))
            .map(|(i, j)| (format!("({i}, {j})"), self.get(i, j)))
            .collect();
        graph.listing(&labelled)
    }
}
