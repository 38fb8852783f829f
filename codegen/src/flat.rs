//! The fast path of a Rust module's function bodies: the emitter prints expressions as flat
//! text and collects the `let`s into runs; only the rest of the module (the sin_cos prologue,
//! the pivot checks and every item around the bodies) goes through tokens, syn and
//! prettyplease, with a marker statement for each run of `let`s and a marker expression for
//! each function's closing expression (its output matrices); each, laid out as prettyplease
//! lays it out (layout.rs), replaces its marker in the formatted file.
//!
//! The thousands of `let`s and output entries of a module are most of its text: this saves
//! building, parsing and formatting their tokens. the crate's test `the_fast_path_is_prettyplease_byte_for_byte` checks
//! the result against the whole file through prettyplease for every bundled vehicle.

use std::fmt::{self, Write as _};

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::layout::{self, Tail};
use crate::target::{Op, Printer, Rust};

/// The macro name of a run's marker; no generated item, name or string stands alone on a
/// line as `__wmr_lets!(k);`.
const LETS: &str = "__wmr_lets";
/// The macro name of a tail's marker, which stands alone on a line as `__wmr_tail!(k)`.
const TAIL: &str = "__wmr_tail";

/// Why flat text or a formatted module could not be put together: a bug of the generator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EmitFault {
    /// Flat text that does not lex as Rust tokens, with the lexer's message.
    Lex {
        /// The text.
        text: String,
        /// The lexer's message.
        error: String,
    },
    /// A line of the formatted module that is not one of the markers, or is there twice.
    Marker(String),
    /// A marker (run of `let`s or tail, and its number) that is missing from the module.
    Missing(&'static str, usize),
}

impl fmt::Display for EmitFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EmitFault::Lex { text, error } => write!(f, "{text}: {error}"),
            EmitFault::Marker(line) => {
                write!(
                    f,
                    "marker {line:?} is not one of the markers, or is there twice"
                )
            }
            EmitFault::Missing(kind, k) => write!(f, "marker {k} of {kind} is missing"),
        }
    }
}

/// One `let` of a run: its name and the flat text of its value.
pub struct Let {
    name: String,
    value: String,
}

/// The statements of a body on the fast path: runs of `let`s and other statements as tokens.
pub enum Piece {
    /// Consecutive `let`s.
    Lets(Vec<Let>),
    /// A statement as tokens (the sin_cos prologue, a pivot check).
    Tokens(TokenStream),
}

/// How a module's function bodies are printed, and the runs of `let`s taken out of them.
#[derive(Default)]
pub struct Bodies {
    /// Whether the `let`s go the fast path.
    fast: bool,
    /// Each run of `let`s, by its marker's number.
    runs: Vec<Vec<Let>>,
    /// Each function's closing expression, by its marker's number.
    tails: Vec<Tail>,
}

impl Bodies {
    /// The `let`s and closing expressions on the fast path (`fast`), or every statement
    /// through tokens and prettyplease (what the fast path is checked against).
    pub fn new(fast: bool) -> Self {
        Bodies {
            fast,
            ..Bodies::default()
        }
    }

    /// Whether the `let`s go the fast path.
    pub fn is_fast(&self) -> bool {
        self.fast
    }

    /// The tokens of fast-path statements: each run of `let`s a marker statement.
    pub fn statements(&mut self, pieces: Vec<Piece>) -> TokenStream {
        let mut out = TokenStream::new();
        for piece in pieces {
            match piece {
                Piece::Tokens(t) => out.extend(t),
                Piece::Lets(run) => {
                    let k = Literal::usize_unsuffixed(self.runs.len());
                    let marker = format_ident!("{}", LETS);
                    out.extend(quote! { #marker!(#k); });
                    self.runs.push(run);
                }
            }
        }
        out
    }

    /// The marker of a function's closing expression, laid out apart.
    pub fn tail(&mut self, tail: Tail) -> TokenStream {
        let k = Literal::usize_unsuffixed(self.tails.len());
        let marker = format_ident!("{}", TAIL);
        self.tails.push(tail);
        quote! { #marker!(#k) }
    }

    /// The formatted module with every marker replaced by its run of `let`s or its tail, at
    /// the marker's indentation; an error names a marker that is missing or left over (a
    /// generator bug).
    pub fn splice(&self, formatted: &str) -> Result<String, EmitFault> {
        if self.runs.is_empty() && self.tails.is_empty() {
            return Ok(formatted.to_string());
        }
        let lets: usize = self
            .runs
            .iter()
            .flatten()
            .map(|l| l.name.len() + l.value.len() + 24)
            .sum();
        let mut out = String::with_capacity(2 * formatted.len() + lets);
        let mut placed = [vec![false; self.runs.len()], vec![false; self.tails.len()]];
        for line in formatted.split_inclusive('\n') {
            let body = line.trim_start_matches(' ');
            let Some((kind, k)) = marker(body) else {
                out.push_str(line);
                continue;
            };
            match placed[kind].get_mut(k) {
                Some(p @ false) => *p = true,
                _ => return Err(EmitFault::Marker(body.to_string())),
            }
            let indent = line.len() - body.len();
            if kind == 0 {
                for l in &self.runs[k] {
                    layout::let_statement(&mut out, indent, &l.name, &l.value);
                }
            } else {
                layout::tail(&mut out, indent, &self.tails[k]);
            }
        }
        for (kind, placed) in placed.iter().enumerate() {
            if let Some(k) = placed.iter().position(|p| !p) {
                return Err(EmitFault::Missing([LETS, TAIL][kind], k));
            }
        }
        Ok(out)
    }
}

/// Which marker a line is (0: a run of `let`s, 1: a tail) and its number.
fn marker(line: &str) -> Option<(usize, usize)> {
    let line = line.trim_end_matches('\n');
    let (kind, k) = if let Some(rest) = line.strip_prefix(LETS) {
        (0, rest.strip_suffix(";")?)
    } else {
        (1, line.strip_prefix(TAIL)?)
    };
    let k = k.strip_prefix("!(")?.strip_suffix(")")?;
    Some((kind, k.parse().ok()?))
}

/// Expression text for an output value or a check: the tokens of flat text.
pub fn tokens(text: &str) -> Result<TokenStream, EmitFault> {
    text.parse::<TokenStream>().map_err(|e| EmitFault::Lex {
        text: text.to_string(),
        error: e.to_string(),
    })
}

/// What a printer's expressions and statements become in a module's tokens.
pub trait IntoTokens {
    /// The tokens, a run of `let`s registered with `bodies` as its marker.
    fn into_tokens(self, bodies: &mut Bodies) -> Result<TokenStream, EmitFault>;
}

impl IntoTokens for TokenStream {
    fn into_tokens(self, _: &mut Bodies) -> Result<TokenStream, EmitFault> {
        Ok(self)
    }
}

impl IntoTokens for String {
    fn into_tokens(self, _: &mut Bodies) -> Result<TokenStream, EmitFault> {
        tokens(&self)
    }
}

impl IntoTokens for Vec<Piece> {
    fn into_tokens(self, bodies: &mut Bodies) -> Result<TokenStream, EmitFault> {
        Ok(bodies.statements(self))
    }
}

/// Rust as flat text, the `let`s in runs: literals and names in `spelling`'s precision,
/// the sin_cos prologue and the pivot checks as the token printer `statements` prints them.
#[derive(Debug, Clone, Copy)]
pub struct Flat<T> {
    /// The precision of literals.
    pub spelling: Rust,
    /// The printer of the statements that are not `let`s.
    pub statements: T,
}

impl<T: Printer<Code = TokenStream, Stmts = TokenStream>> Printer for Flat<T> {
    type Code = String;
    type Stmts = Vec<Piece>;

    fn literal(&self, x: f64) -> String {
        self.spelling.lit(x).to_string()
    }

    fn name(&self, name: &str) -> String {
        name.to_string()
    }

    fn input(&self, array: &str, k: usize) -> String {
        let mut s = String::with_capacity(array.len() + 4);
        let _ = write!(s, "{array}[{k}]");
        s
    }

    fn neg(&self, x: String) -> String {
        let mut s = String::with_capacity(x.len() + 1);
        s.push('-');
        s.push_str(&x);
        s
    }

    fn paren(&self, x: String) -> String {
        let mut s = String::with_capacity(x.len() + 2);
        s.push('(');
        s.push_str(&x);
        s.push(')');
        s
    }

    fn binary(&self, mut a: String, op: Op, b: String) -> String {
        let op = match op {
            Op::Add => " + ",
            Op::Sub => " - ",
            Op::Mul => " * ",
            Op::Div => " / ",
        };
        a.reserve(op.len() + b.len());
        a.push_str(op);
        a.push_str(&b);
        a
    }

    fn sin_cos(&self, angles: &[usize]) -> Vec<Piece> {
        let t = self.statements.sin_cos(angles);
        if t.is_empty() {
            vec![]
        } else {
            vec![Piece::Tokens(t)]
        }
    }

    fn let_(&self, name: &str, value: String) -> Vec<Piece> {
        vec![Piece::Lets(vec![Let {
            name: name.to_string(),
            value,
        }])]
    }

    fn guard(&self, p: String, s: String, what: &str) -> Vec<Piece> {
        // What a check reads is a let or atomic.
        let as_tokens = |x: &str| tokens(x).expect("a check reads a name or an atom");
        let t = self.statements.guard(as_tokens(&p), as_tokens(&s), what);
        vec![Piece::Tokens(t)]
    }

    fn then(&self, a: &mut Vec<Piece>, b: Vec<Piece>) {
        for piece in b {
            match (a.last_mut(), piece) {
                (Some(Piece::Lets(run)), Piece::Lets(more)) => run.extend(more),
                (_, piece) => a.push(piece),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::target::{Precision, RustLanes};

    #[test]
    fn markers_are_read_back_by_number() {
        assert_eq!(marker("__wmr_lets!(12);\n"), Some((0, 12)));
        assert_eq!(marker("__wmr_lets!(0);"), Some((0, 0)));
        assert_eq!(marker("__wmr_tail!(3)\n"), Some((1, 3)));
        assert_eq!(marker("__wmr_tail!(3);\n"), None);
        assert_eq!(marker("let t1 = __wmr_lets;\n"), None);
    }

    #[test]
    fn a_run_of_lets_replaces_its_marker_at_its_indentation() {
        let p = Flat {
            spelling: Rust(Precision::F64),
            statements: RustLanes,
        };
        let mut pieces = p.let_("t1", p.binary(p.name("a"), Op::Mul, p.literal(2.0)));
        p.then(&mut pieces, p.let_("t2", p.neg(p.paren(p.input("psi", 1)))));
        let mut bodies = Bodies::new(true);
        let tokens = bodies.statements(pieces);
        assert_eq!(tokens.to_string(), "__wmr_lets ! (0) ;");
        let spliced = bodies
            .splice("fn f() {\n        __wmr_lets!(0);\n}\n")
            .unwrap();
        assert_eq!(
            spliced,
            "fn f() {\n        let t1 = a * 2.0;\n        let t2 = -(psi[1]);\n}\n"
        );
        assert!(bodies.splice("fn f() {}\n").is_err());
    }
}
