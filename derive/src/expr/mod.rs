//! A small symbolic engine: a hash-consed graph of expression nodes addressed
//! by [`Id`]s. Every node is built in canonical form (constants folded, sums
//! and products flattened and ordered, like terms collected), so equal
//! subterms are stored once and the graph stays shared rather than a tree.

mod build;
mod diff;
mod eval;
mod hash;
mod matrix;
mod print;

pub use diff::TimeDerivative;
pub use eval::Values;
pub use matrix::Mat;
pub use print::{ExprDisplay, MatDisplay};

/// The address of a node in a [`Graph`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// The node's position in the graph (creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A named input of the graph: a steering angle or an independent rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol(u32);

impl Symbol {
    /// The symbol's position in the graph's symbol table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One expression node. Children always have smaller ids than their parent.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored by its bits (never -0.0, never NaN).
    Const(u64),
    /// A symbol.
    Symbol(Symbol),
    /// sin of a symbol.
    Sin(Symbol),
    /// cos of a symbol.
    Cos(Symbol),
    /// A sum of two or more terms: sorted, no nested sums, like terms collected, at most one constant.
    Sum(Box<[Id]>),
    /// A product of two or more factors: sorted, no nested products, at most one constant.
    Product(Box<[Id]>),
    /// The reciprocal 1/x of a non-constant node.
    Recip(Id),
}

/// A hash-consed expression graph.
///
/// Expressions print as infix text through [`Graph::display`], and as a
/// listing that writes each shared node once through [`Graph::dump`]:
///
/// ```
/// use wmr_derive::expr::Graph;
///
/// let mut g = Graph::new();
/// let x = g.symbol("x");
/// let y = g.symbol("y");
/// let xy = g.mul(x, y);
/// let one = g.one();
/// let e = g.add(xy, one);
/// assert_eq!(g.display(e).to_string(), "x * y + 1");
///
/// // x * y is used twice below, so the listing gives it its own line (node 2).
/// let f = g.sub(e, xy);
/// let h = g.mul(xy, x);
/// assert_eq!(g.display(f).to_string(), "1", "like terms cancel");
/// assert_eq!(g.display(h).to_string(), "x * x * y", "products flatten");
/// assert_eq!(g.dump(&[e, xy]), "%2 = x * y\nout[0] = %2 + 1\nout[1] = %2");
/// ```
#[derive(Debug, Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    index: hash::Map<Node, Id>,
    symbols: Vec<SymbolInfo>,
}

/// A symbol's name and, for a bound symbol, the expression it stands for.
#[derive(Debug, Clone)]
struct SymbolInfo {
    name: String,
    definition: Option<Id>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// The node at an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// The id of the node at a position (ids are dense, 0..len).
    pub fn id_at(&self, index: usize) -> Id {
        assert!(index < self.nodes.len(), "no node at {index}");
        Id(index as u32)
    }

    /// The id of a node already in the graph, without adding it.
    pub fn find(&self, node: &Node) -> Option<Id> {
        self.index.get(node).copied()
    }

    /// Number of distinct nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the graph holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// A new input symbol with a name (e.g. `psi_1`), as a node.
    pub fn symbol(&mut self, name: &str) -> Id {
        self.new_symbol(name, None)
    }

    /// A new symbol bound to an expression: a named intermediate that the
    /// generated code computes once, and that products refer to as a whole
    /// (flattening stops there). Its time derivative is its definition's,
    /// unless a rate is given.
    pub fn bind(&mut self, name: &str, definition: Id) -> Id {
        self.new_symbol(name, Some(definition))
    }

    fn new_symbol(&mut self, name: &str, definition: Option<Id>) -> Id {
        let s = Symbol(self.symbols.len() as u32);
        self.symbols.push(SymbolInfo {
            name: name.to_string(),
            definition,
        });
        self.intern(Node::Symbol(s))
    }

    /// The expression a bound symbol stands for; `None` for an input.
    pub fn definition(&self, s: Symbol) -> Option<Id> {
        self.symbols[s.index()].definition
    }

    /// The definition behind a node, if it is a bound symbol.
    pub fn definition_of(&self, id: Id) -> Option<Id> {
        self.as_symbol(id).and_then(|s| self.definition(s))
    }

    /// The input symbols (those without a definition), in creation order.
    pub fn inputs(&self) -> impl Iterator<Item = Symbol> + '_ {
        (0..self.symbols.len() as u32)
            .map(Symbol)
            .filter(|s| self.definition(*s).is_none())
    }

    /// The symbol a `Symbol` node stands for.
    pub fn as_symbol(&self, id: Id) -> Option<Symbol> {
        match self.node(id) {
            Node::Symbol(s) => Some(*s),
            _ => None,
        }
    }

    /// A symbol's name.
    pub fn symbol_name(&self, s: Symbol) -> &str {
        &self.symbols[s.index()].name
    }

    /// Number of symbols.
    pub fn symbol_count(&self) -> usize {
        self.symbols.len()
    }

    /// The constant value of a node, if it is one.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(*bits)),
            _ => None,
        }
    }

    /// The children of a node.
    pub fn children(&self, id: Id) -> &[Id] {
        match self.node(id) {
            Node::Sum(xs) | Node::Product(xs) => xs,
            Node::Recip(x) => std::slice::from_ref(x),
            _ => &[],
        }
    }

    /// Stores a node once; returns the id of the existing copy if there is one.
    fn intern(&mut self, node: Node) -> Id {
        use std::collections::hash_map::Entry;
        match self.index.entry(node) {
            Entry::Occupied(e) => *e.get(),
            Entry::Vacant(e) => {
                let id = Id(self.nodes.len() as u32);
                self.nodes.push(e.key().clone());
                e.insert(id);
                id
            }
        }
    }
}
