//! The layout of one `let name = value;` of straight-line arithmetic, line breaks and
//! indentation exactly as prettyplease gives them, without building a syntax tree of the
//! whole file.
//!
//! The value is the flat text of the expression as the flat printer writes it (flat.rs):
//! binary operators between single spaces, `-` tight against its operand, parentheses tight,
//! names, literals and `array[k]` as atoms. A statement that fits its line is that text; a
//! longer one is read back into the tree Rust's grammar gives it (`+ -` below `* /`, all
//! left-associative, unary `-` above both) and laid out by the algorithm prettyplease uses
//! (Oppen's, as adapted in rustc's pretty printer): every binary expression is the pair of
//! boxes `ibox(4) ibox(-4) left end break op right end`, a break is taken where what follows
//! up to the next break does not fit the line.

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
    let mut tokens = vec![
        Token::Begin(0),
        Token::Text("let "),
        Token::Text(name),
        Token::Text(" = "),
        Token::Break(0, true),
    ];
    tree.tokens(&mut tokens);
    tokens.extend([Token::End, Token::Text(";"), Token::Break(INFINITY, false)]);
    print(out, indent, &tokens);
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
    fn tokens(&self, out: &mut Vec<Token<'a>>) {
        match self {
            Expr::Atom(s) => out.push(Token::Text(s)),
            Expr::Neg(x) => {
                out.push(Token::Text("-"));
                x.tokens(out);
            }
            Expr::Paren(x) => {
                out.push(Token::Text("("));
                x.tokens(out);
                out.push(Token::Text(")"));
            }
            Expr::Binary(a, op, b) => {
                out.extend([Token::Begin(INDENT), Token::Begin(-INDENT)]);
                a.tokens(out);
                out.extend([
                    Token::End,
                    Token::Break(1, false),
                    Token::Text(op.0),
                    Token::Text(" "),
                ]);
                b.tokens(out);
                out.push(Token::End);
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
    /// A place to break the line: its blank space when not taken, and whether it never is.
    Break(isize, bool),
    /// The start of an inconsistent box: the indentation its breaks add when it is broken.
    Begin(isize),
    /// The end of the innermost box.
    End,
}

/// How a box is printed: on one line, or broken, with the indentation to restore after it.
#[derive(Clone, Copy)]
enum Frame {
    Fits,
    Broken(isize),
}

/// Prints tokens that start at column `indent` (the last a break always taken, printed as
/// the newline), as prettyplease's printer does: the size of a box reaches to the first break
/// after its end, the size of a break to the next break at its depth or above, and a box or a
/// break that does not fit what is left of the line breaks.
fn print(out: &mut String, indent: usize, tokens: &[Token]) {
    let sizes = sizes(tokens);
    let mut space = space(indent);
    let mut indent = indent as isize;
    let mut pending = indent;
    let mut frames: Vec<Frame> = Vec::new();
    let (last, tokens) = tokens.split_last().expect("a statement ends in a break");
    debug_assert!(matches!(last, Token::Break(INFINITY, false)));
    for (token, &size) in tokens.iter().zip(&sizes) {
        match *token {
            Token::Text(s) => {
                out.extend(std::iter::repeat_n(' ', pending as usize));
                pending = 0;
                out.push_str(s);
                space -= s.len() as isize;
            }
            Token::Begin(offset) => {
                if size > space {
                    frames.push(Frame::Broken(indent));
                    indent += offset;
                } else {
                    frames.push(Frame::Fits);
                }
            }
            Token::End => {
                if let Some(Frame::Broken(outer)) = frames.pop() {
                    indent = outer;
                }
            }
            Token::Break(blank, never) => {
                let fits = never
                    || match frames.last() {
                        Some(Frame::Fits) => true,
                        // Every box here is inconsistent: each break on its own.
                        Some(Frame::Broken(_)) | None => size <= space,
                    };
                if fits {
                    pending += blank;
                    space -= blank;
                } else {
                    out.push('\n');
                    pending = indent;
                    space = (MARGIN as isize - indent).max(MIN_SPACE as isize);
                }
            }
        }
    }
    out.push('\n');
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
            Token::Begin(_) => {
                sizes[i] = -total;
                open.push(i);
            }
            Token::End => {
                sizes[i] = 1;
                open.push(i);
            }
            Token::Break(blank, _) => {
                settle(tokens, &mut sizes, &mut open, total);
                sizes[i] = -total;
                open.push(i);
                total += blank;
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
            Token::Begin(_) => {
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
            Token::Break(..) => {
                open.pop();
                sizes[i] += total;
                if depth == 0 {
                    break;
                }
            }
            Token::Text(_) => unreachable!("text is never pending"),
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
