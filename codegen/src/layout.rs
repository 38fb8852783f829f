//! The layout of a function body's `let name = value;` of straight-line arithmetic and of
//! its closing expression (`Ok(..)`, a struct, a tuple of `SMatrix::from_array_storage(..)`),
//! line breaks and indentation exactly as prettyplease gives them, without a syntax tree.
//!
//! An expression is the flat text the flat printer writes (flat.rs): binary operators
//! between single spaces, `-` tight against its operand, parentheses tight, names, literals
//! and `array[k]` as atoms. A `let` that fits its line is that text; otherwise the text is
//! read back into the tree Rust's grammar gives it (`+ -` below `* /`, all left-associative,
//! unary `-` above both), and the statement is laid out by the algorithm prettyplease uses
//! (Oppen's, as adapted in rustc's pretty printer) from the boxes and breaks prettyplease
//! prints each kind of expression with (a binary expression is `ibox(4) ibox(-4) left end
//! break op right end`, a call's arguments a consistent box, ...): a break is taken where
//! what follows it up to the next break does not fit the line.

/// Column past which prettyplease breaks a line.
const MARGIN: usize = 89;
/// The narrowest line prettyplease lays out, however deep the indentation.
const MIN_SPACE: usize = 60;
/// One indentation level.
const INDENT: isize = 4;
/// The size of a break that is always taken (prettyplease's `SIZE_INFINITY`).
const INFINITY: isize = 0xffff;

/// Appends `let name = value;` and a newline to `out`, at `indent` columns.
pub fn let_statement(out: &mut String, indent: usize, name: &str, value: &str) {
    let width = "let ".len() + name.len() + " = ".len() + value.len() + ";".len();
    // The statement's box and everything in it fit: no break is taken.
    if width <= space(indent) as usize {
        out.reserve(indent + width + 1);
        out.extend(std::iter::repeat_n(' ', indent));
        for s in ["let ", name, " = ", value, ";\n"] {
            out.push_str(s);
        }
        return;
    }
    let tree = Parser::new(value).expression(0);
    let mut p = Tokens::default();
    p.ibox(0);
    p.word("let ");
    p.word(name);
    p.word(" = ");
    p.neverbreak();
    tree.tokens(&mut p);
    p.end();
    p.word(";");
    p.hardbreak();
    p.print(out, indent);
}

/// What a function returns, its matrices' entries as flat expression text.
pub enum Tail {
    /// `Ok(x)`.
    Ok(Box<Tail>),
    /// `(a, b, ..)`.
    Tuple(Vec<Tail>),
    /// `Name { field: x, .. }`.
    Struct(String, Vec<(String, Tail)>),
    /// `SMatrix::from_array_storage(ArrayStorage([[..], ..]))`, the entries column by column.
    Matrix(Vec<Vec<String>>),
}

/// Appends a function's closing expression and a newline to `out`, at `indent` columns.
pub fn tail(out: &mut String, indent: usize, tail: &Tail) {
    let mut p = Tokens::default();
    p.ibox(0);
    tail.tokens(&mut p);
    p.end();
    p.hardbreak();
    p.print(out, indent);
}

impl Tail {
    /// An argument of a call that prettyplease prints hugging the parentheses.
    fn blocklike(&self) -> bool {
        !matches!(self, Tail::Ok(_) | Tail::Matrix(_))
    }

    fn tokens<'a>(&'a self, p: &mut Tokens<'a>) {
        match self {
            Tail::Ok(x) => p.call("Ok", &[Arg::Tail(x)]),
            Tail::Tuple(xs) => {
                p.word("(");
                p.cbox(INDENT);
                p.zerobreak();
                for (i, x) in xs.iter().enumerate() {
                    x.tokens(p);
                    if xs.len() == 1 {
                        p.word(",");
                        p.zerobreak();
                    } else {
                        p.trailing_comma(i + 1 == xs.len());
                    }
                }
                p.offset(-INDENT);
                p.end();
                p.word(")");
            }
            Tail::Struct(name, fields) => {
                p.cbox(INDENT);
                p.ibox(-INDENT);
                p.word(name);
                p.end();
                p.word(" {");
                p.space_if_nonempty();
                for (i, (field, x)) in fields.iter().enumerate() {
                    p.word(field);
                    p.word(": ");
                    p.ibox(0);
                    x.tokens(p);
                    p.end();
                    p.trailing_comma_or_space(i + 1 == fields.len());
                }
                p.offset(-INDENT);
                p.end_with_max_width(34);
                p.word("}");
            }
            Tail::Matrix(columns) => {
                p.call("SMatrix::from_array_storage", &[Arg::Storage(columns)])
            }
        }
    }
}

/// An argument of a call in a [`Tail`].
enum Arg<'a> {
    /// A tail of its own.
    Tail(&'a Tail),
    /// `ArrayStorage([[..], ..])` of the columns of a matrix.
    Storage(&'a [Vec<String>]),
    /// `[[..], ..]`: the columns of a matrix.
    Columns(&'a [Vec<String>]),
}

impl<'a> Arg<'a> {
    fn blocklike(&self) -> bool {
        match self {
            Arg::Tail(t) => t.blocklike(),
            Arg::Storage(_) => false,
            Arg::Columns(_) => true,
        }
    }

    fn tokens(&self, p: &mut Tokens<'a>) {
        match *self {
            Arg::Tail(t) => t.tokens(p),
            Arg::Storage(columns) => p.call("ArrayStorage", &[Arg::Columns(columns)]),
            Arg::Columns(columns) => {
                p.array(columns.len(), |p, j| {
                    let column = &columns[j];
                    p.array(column.len(), |p, i| {
                        let x = &column[i];
                        // Without a binary operator, an entry is words without a break.
                        if x.contains(' ') {
                            Parser::new(x).expression(0).tokens(p);
                        } else {
                            p.word(x);
                        }
                    });
                });
            }
        }
    }
}

/// What is left of a line that starts at `indent`.
fn space(indent: usize) -> isize {
    MARGIN.saturating_sub(indent).max(MIN_SPACE) as isize
}

/// A binary operator of the emitted arithmetic, by its text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Op(&'static str);

impl Op {
    /// The operator at the start of `s`, followed by a space, if any.
    fn at(s: &str) -> Option<Op> {
        let op = match s.as_bytes() {
            [b'+', b' ', ..] => "+",
            [b'-', b' ', ..] => "-",
            [b'*', b' ', ..] => "*",
            [b'/', b' ', ..] => "/",
            _ => return None,
        };
        Some(Op(op))
    }

    /// Binding strength: `* /` above `+ -`.
    fn precedence(self) -> u8 {
        match self.0 {
            "*" | "/" => 2,
            _ => 1,
        }
    }
}

/// An expression as Rust's grammar reads its flat text.
#[derive(Debug, PartialEq)]
enum Expr<'a> {
    /// A name, a literal or `array[k]`.
    Atom(&'a str),
    /// `-x`.
    Neg(Box<Expr<'a>>),
    /// `(x)`.
    Paren(Box<Expr<'a>>),
    /// `a op b`.
    Binary(Box<Expr<'a>>, Op, Box<Expr<'a>>),
}

impl<'a> Expr<'a> {
    /// The tokens prettyplease prints this expression as.
    fn tokens(&self, p: &mut Tokens<'a>) {
        match self {
            Expr::Atom(s) => p.word(s),
            Expr::Neg(x) => {
                p.word("-");
                x.tokens(p);
            }
            Expr::Paren(x) => {
                p.word("(");
                x.tokens(p);
                p.word(")");
            }
            Expr::Binary(a, op, b) => {
                p.ibox(INDENT);
                p.ibox(-INDENT);
                a.tokens(p);
                p.end();
                p.space();
                p.word(op.0);
                p.word(" ");
                b.tokens(p);
                p.end();
            }
        }
    }
}

/// Reads flat expression text back into its tree (precedence climbing).
struct Parser<'a> {
    rest: &'a str,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Self {
        Parser { rest: text }
    }

    /// Operands joined by operators of at least `min` precedence, left to right.
    fn expression(&mut self, min: u8) -> Expr<'a> {
        let mut left = self.unary();
        while let Some(op) = self.rest.strip_prefix(' ').and_then(Op::at) {
            if op.precedence() < min {
                break;
            }
            // " op " and the operand after it.
            self.rest = &self.rest[3..];
            let right = self.expression(op.precedence() + 1);
            left = Expr::Binary(Box::new(left), op, Box::new(right));
        }
        left
    }

    /// `-x`, `(x)` or an atom.
    fn unary(&mut self) -> Expr<'a> {
        if let Some(rest) = self.rest.strip_prefix('-') {
            self.rest = rest;
            return Expr::Neg(Box::new(self.unary()));
        }
        if let Some(rest) = self.rest.strip_prefix('(') {
            self.rest = rest;
            let inner = self.expression(0);
            self.rest = self
                .rest
                .strip_prefix(')')
                .expect("flat expression text closes its parentheses");
            return Expr::Paren(Box::new(inner));
        }
        let end = self.rest.find([' ', ')']).unwrap_or(self.rest.len());
        let (atom, rest) = self.rest.split_at(end);
        assert!(!atom.is_empty(), "flat expression text has an operand here");
        self.rest = rest;
        Expr::Atom(atom)
    }
}

/// A token of the layout algorithm.
#[derive(Debug, Clone, Copy)]
enum Token<'a> {
    /// Text printed as it is.
    Text(&'a str),
    /// Nothing, of infinite width: the box it is in breaks.
    Wide,
    /// A place to break the line.
    Break(Break),
    /// The start of a box: the indentation its breaks add when it is broken, and whether
    /// all of them break then (consistent) or each only where what follows does not fit.
    Begin(isize, bool),
    /// The end of the innermost box.
    End,
}

/// A place to break the line.
#[derive(Debug, Clone, Copy, Default)]
struct Break {
    /// The spaces printed when the line does not break here.
    blank: isize,
    /// The indentation it adds to its box's when it breaks.
    offset: isize,
    /// Whether a `,` ends the line when it breaks here.
    comma: bool,
    /// Whether it never breaks.
    never: bool,
    /// Whether it goes away at the end of its box.
    if_nonempty: bool,
}

/// The tokens of one statement, built with prettyplease's primitives (its `convenience.rs`),
/// and its width so far.
#[derive(Default)]
struct Tokens<'a> {
    tokens: Vec<Token<'a>>,
    total: isize,
    /// The open boxes: where each begins, and the width before it.
    open: Vec<isize>,
}

impl<'a> Tokens<'a> {
    fn word(&mut self, s: &'a str) {
        self.tokens.push(Token::Text(s));
        self.total += s.len() as isize;
    }

    fn begin(&mut self, offset: isize, consistent: bool) {
        self.tokens.push(Token::Begin(offset, consistent));
        self.open.push(self.total);
    }

    fn ibox(&mut self, offset: isize) {
        self.begin(offset, false);
    }

    fn cbox(&mut self, offset: isize) {
        self.begin(offset, true);
    }

    fn brk(&mut self, b: Break) {
        self.tokens.push(Token::Break(b));
        self.total += b.blank;
    }

    fn zerobreak(&mut self) {
        self.brk(Break::default());
    }

    fn space(&mut self) {
        self.brk(Break {
            blank: 1,
            ..Break::default()
        });
    }

    fn neverbreak(&mut self) {
        self.brk(Break {
            never: true,
            ..Break::default()
        });
    }

    fn hardbreak(&mut self) {
        self.brk(Break {
            blank: INFINITY,
            ..Break::default()
        });
    }

    fn space_if_nonempty(&mut self) {
        self.brk(Break {
            blank: 1,
            if_nonempty: true,
            ..Break::default()
        });
    }

    fn trailing_comma(&mut self, is_last: bool) {
        if is_last {
            self.brk(Break {
                comma: true,
                ..Break::default()
            });
        } else {
            self.word(",");
            self.space();
        }
    }

    fn trailing_comma_or_space(&mut self, is_last: bool) {
        if is_last {
            self.brk(Break {
                blank: 1,
                comma: true,
                ..Break::default()
            });
        } else {
            self.word(",");
            self.space();
        }
    }

    /// Adds to the indentation of the last break.
    fn offset(&mut self, offset: isize) {
        match self.tokens.last_mut() {
            Some(Token::Break(b)) => b.offset += offset,
            Some(Token::Begin(..)) => {}
            _ => unreachable!("an offset follows a break or a box"),
        }
    }

    /// The end of a box; a box of one break goes away, and so does a last break that
    /// goes only with content.
    fn end(&mut self) {
        let n = self.tokens.len();
        if let Some(&Token::Break(b)) = self.tokens.last() {
            if n >= 2 && matches!(self.tokens[n - 2], Token::Begin(..)) {
                self.tokens.truncate(n - 2);
                self.total -= b.blank;
                self.open.pop();
                return;
            }
            if b.if_nonempty {
                self.tokens.pop();
                self.total -= b.blank;
            }
        }
        self.tokens.push(Token::End);
        self.open.pop();
    }

    /// The end of a box that breaks if it is wider than `max`.
    fn end_with_max_width(&mut self, max: isize) {
        let start = *self.open.last().expect("an open box");
        if self.total - start > max {
            self.tokens.push(Token::Wide);
            self.total += INFINITY;
        }
        self.end();
    }

    /// `path(args)`: one block-like argument hugs the parentheses, others go one per line
    /// when they do not fit.
    fn call(&mut self, path: &'a str, args: &[Arg<'a>]) {
        self.word(path);
        self.word("(");
        match args {
            [arg] if arg.blocklike() => arg.tokens(self),
            _ => {
                self.cbox(INDENT);
                self.zerobreak();
                for (i, arg) in args.iter().enumerate() {
                    arg.tokens(self);
                    self.trailing_comma(i + 1 == args.len());
                }
                self.offset(-INDENT);
                self.end();
            }
        }
        self.word(")");
    }

    /// `[x_0, .., x_n-1]` of elements that are not integer literals, each printed by `each`.
    fn array(&mut self, n: usize, mut each: impl FnMut(&mut Self, usize)) {
        if n == 0 {
            self.word("[]");
            return;
        }
        self.word("[");
        self.cbox(INDENT);
        self.zerobreak();
        for i in 0..n {
            each(self, i);
            self.trailing_comma(i + 1 == n);
        }
        self.offset(-INDENT);
        self.end();
        self.word("]");
    }

    /// Prints the tokens from column `indent` (the last a break always taken, printed as
    /// the newline), as prettyplease's printer does: the size of a box reaches to the first
    /// break after its end, the size of a break to the next break at its depth or above, and
    /// a box or a break that does not fit what is left of the line breaks.
    fn print(&self, out: &mut String, indent: usize) {
        let tokens = &self.tokens;
        let sizes = sizes(tokens);
        let mut space = space(indent);
        let mut indent = indent as isize;
        let mut pending = indent;
        // The open boxes: broken (with the indentation to restore after) or on one line.
        let mut frames: Vec<Option<(isize, bool)>> = Vec::new();
        let (last, tokens) = tokens.split_last().expect("a statement ends in a break");
        debug_assert!(matches!(last, Token::Break(b) if b.blank == INFINITY));
        for (token, &size) in tokens.iter().zip(&sizes) {
            match *token {
                Token::Text(s) => {
                    out.extend(std::iter::repeat_n(' ', pending as usize));
                    pending = 0;
                    out.push_str(s);
                    space -= s.len() as isize;
                }
                Token::Wide => {
                    out.extend(std::iter::repeat_n(' ', pending as usize));
                    pending = 0;
                }
                Token::Begin(offset, consistent) => {
                    if size > space {
                        frames.push(Some((indent, consistent)));
                        indent += offset;
                    } else {
                        frames.push(None);
                    }
                }
                Token::End => {
                    if let Some(Some((outer, _))) = frames.pop() {
                        indent = outer;
                    }
                }
                Token::Break(b) => {
                    let fits = b.never
                        || match frames.last() {
                            Some(None) => true,
                            Some(Some((_, true))) => false,
                            Some(Some((_, false))) | None => size <= space,
                        };
                    if fits {
                        pending += b.blank;
                        space -= b.blank;
                    } else {
                        if b.comma {
                            out.extend(std::iter::repeat_n(' ', pending as usize));
                            out.push(',');
                        }
                        out.push('\n');
                        let at = indent + b.offset;
                        pending = at;
                        space = (MARGIN as isize - at).max(MIN_SPACE as isize);
                    }
                }
            }
        }
        out.push('\n');
    }
}

/// The size of every token, as prettyplease's scan computes it.
fn sizes(tokens: &[Token]) -> Vec<isize> {
    let mut sizes = vec![0; tokens.len()];
    // Boxes and breaks whose size is not known yet, innermost last.
    let mut open: Vec<usize> = Vec::new();
    let mut total: isize = 0;
    for (i, token) in tokens.iter().enumerate() {
        match *token {
            Token::Text(s) => {
                sizes[i] = s.len() as isize;
                total += s.len() as isize;
            }
            Token::Wide => {
                sizes[i] = INFINITY;
                total += INFINITY;
            }
            Token::Begin(..) => {
                sizes[i] = -total;
                open.push(i);
            }
            Token::End => {
                sizes[i] = 1;
                open.push(i);
            }
            Token::Break(b) => {
                settle(tokens, &mut sizes, &mut open, total);
                sizes[i] = -total;
                open.push(i);
                total += b.blank;
            }
        }
    }
    sizes
}

/// At a break: the sizes of the boxes closed since the last break, of the breaks in them,
/// and of the last break of the current box become known (prettyplease's `check_stack`).
fn settle(tokens: &[Token], sizes: &mut [isize], open: &mut Vec<usize>, total: isize) {
    let mut depth = 0usize;
    while let Some(&i) = open.last() {
        match tokens[i] {
            Token::Begin(..) => {
                if depth == 0 {
                    break;
                }
                open.pop();
                sizes[i] += total;
                depth -= 1;
            }
            Token::End => {
                open.pop();
                depth += 1;
            }
            Token::Break(_) => {
                open.pop();
                sizes[i] += total;
                if depth == 0 {
                    break;
                }
            }
            Token::Text(_) | Token::Wide => unreachable!("text is never pending"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laid_out(indent: usize, name: &str, value: &str) -> String {
        let mut out = String::new();
        let_statement(&mut out, indent, name, value);
        out
    }

    #[test]
    fn flat_text_reads_back_with_rust_precedence_and_associativity() {
        let atom = |s| Box::new(Expr::Atom(s));
        // -a * b / c - d: unary minus binds tightest, then * and / from the left.
        let e = Parser::new("-a * b / c - d").expression(0);
        let neg_a = Box::new(Expr::Neg(atom("a")));
        let product = Box::new(Expr::Binary(neg_a, Op("*"), atom("b")));
        let quotient = Box::new(Expr::Binary(product, Op("/"), atom("c")));
        assert_eq!(e, Expr::Binary(quotient, Op("-"), atom("d")));
        let e = Parser::new("psi[0] + (t1 - 2.5)").expression(0);
        let paren = Expr::Paren(Box::new(Expr::Binary(atom("t1"), Op("-"), atom("2.5"))));
        assert_eq!(e, Expr::Binary(atom("psi[0]"), Op("+"), Box::new(paren)));
    }

    #[test]
    fn a_statement_that_fits_is_one_line() {
        assert_eq!(
            laid_out(4, "t1", "-4.0 * (c1 + s1)"),
            "    let t1 = -4.0 * (c1 + s1);\n"
        );
    }

    #[test]
    fn a_closing_expression_breaks_its_calls_and_arrays_as_prettyplease_does() {
        let m = |cols: &[&[&str]]| {
            Tail::Matrix(
                cols.iter()
                    .map(|c| c.iter().map(|x| x.to_string()).collect())
                    .collect(),
            )
        };
        let mut out = String::new();
        let h = m(&[
            &["tp_10", "tp_20"],
            &["tp_11", "tp_21"],
            &["tp_12", "tp_22"],
        ]);
        tail(&mut out, 4, &Tail::Ok(Box::new(h)));
        // As in the paper module's `h`.
        assert_eq!(
            out,
            "    Ok(\n        SMatrix::from_array_storage(\n            \
             ArrayStorage([[tp_10, tp_20], [tp_11, tp_21], [tp_12, tp_22]]),\n        ),\n    )\n"
        );
        let mut out = String::new();
        let fields = vec![
            ("g".to_string(), m(&[&["t1"]])),
            ("tp".to_string(), m(&[&["-t2"]])),
        ];
        tail(&mut out, 4, &Tail::Struct("DynamicsTerms".into(), fields));
        assert_eq!(
            out,
            "    DynamicsTerms {\n        g: SMatrix::from_array_storage(ArrayStorage([[t1]])),\n        \
             tp: SMatrix::from_array_storage(ArrayStorage([[-t2]])),\n    }\n"
        );
    }

    #[test]
    fn a_long_statement_breaks_before_the_operators_that_do_not_fit() {
        // As prettyplease lays out a statement of the carrier6 module.
        assert_eq!(
            laid_out(
                4,
                "t8",
                "(t1 * t1 + 277.7777777777778) * (69.44444444444446 + t2 * t2) * (69.44444444444446 + t3 * t3)"
            ),
            "    let t8 = (t1 * t1 + 277.7777777777778) * (69.44444444444446 + t2 * t2)\n        \
             * (69.44444444444446 + t3 * t3);\n"
        );
    }
}
