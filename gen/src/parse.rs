//! The expression language of model files: a small recursive-descent parser
//! producing an owned syntax tree with byte spans.
//!
//! Grammar (precedence as in the `meval` crate, loosest first):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := atom ('^' unary)?          -- right-associative, binds tighter than unary minus
//! atom    := number | ident | ident '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! So `-2^2 = -4`, `2^3^2 = 2^9` and `2^-1 = 0.5`.

use std::fmt;

/// A byte range inside the parsed text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    fn join(self, other: Span) -> Span {
        Span { start: self.start.min(other.start), end: self.end.max(other.end) }
    }
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// A node of the syntax tree.
#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    Num(f64),
    Ident(String),
    Neg(Box<Ast>),
    Bin(BinOp, Box<Ast>, Box<Ast>),
    /// `name(args)`: a function call or, when `name` is a state, a delayed value.
    Call(String, Span, Vec<Ast>),
}

/// A syntax-tree node with its span in the source text.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    pub kind: AstKind,
    pub span: Span,
}

/// A syntax error at a byte offset of the parsed text.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntaxError {
    pub offset: usize,
    pub message: String,
}

impl fmt::Display for SyntaxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    End,
}

struct Lexer<'a> {
    src: &'a str,
    pos: usize,
}

impl<'a> Lexer<'a> {
    fn next_token(&mut self) -> Result<(Tok, Span), SyntaxError> {
        let bytes = self.src.as_bytes();
        while self.pos < bytes.len() && (bytes[self.pos] as char).is_ascii_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        if start >= bytes.len() {
            return Ok((Tok::End, Span { start, end: start }));
        }
        let c = bytes[start] as char;
        if c.is_ascii_digit() || c == '.' {
            let mut end = start;
            while end < bytes.len() && ((bytes[end] as char).is_ascii_digit() || bytes[end] == b'.') {
                end += 1;
            }
            if end < bytes.len() && (bytes[end] == b'e' || bytes[end] == b'E') {
                let mut e = end + 1;
                if e < bytes.len() && (bytes[e] == b'+' || bytes[e] == b'-') {
                    e += 1;
                }
                if e < bytes.len() && (bytes[e] as char).is_ascii_digit() {
                    while e < bytes.len() && (bytes[e] as char).is_ascii_digit() {
                        e += 1;
                    }
                    end = e;
                }
            }
            let text = &self.src[start..end];
            let value: f64 = text
                .parse()
                .map_err(|_| SyntaxError { offset: start, message: format!("malformed number `{text}`") })?;
            if !value.is_finite() {
                return Err(SyntaxError { offset: start, message: format!("the number `{text}` is not finite") });
            }
            self.pos = end;
            return Ok((Tok::Num(value), Span { start, end }));
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let mut end = start;
            while end < bytes.len() && ((bytes[end] as char).is_ascii_alphanumeric() || bytes[end] == b'_') {
                end += 1;
            }
            self.pos = end;
            return Ok((Tok::Ident(self.src[start..end].to_string()), Span { start, end }));
        }
        if "+-*/^(),".contains(c) {
            self.pos += 1;
            return Ok((Tok::Op(c), Span { start, end: start + 1 }));
        }
        let ch = self.src[start..].chars().next().unwrap_or('?');
        Err(SyntaxError { offset: start, message: format!("unexpected character `{ch}`") })
    }
}

struct Parser<'a> {
    lex: Lexer<'a>,
    tok: Tok,
    span: Span,
    /// Nesting depth of parentheses, calls, signs and powers being parsed.
    depth: usize,
}

/// The deepest nesting (parentheses, function calls, unary signs, powers) an
/// expression may have: the parser, the lowering and the differentiation
/// recurse over it, so it is bounded with a clear error instead of a stack
/// overflow. Long sums and products are no deeper than their operands: they
/// are built as balanced trees.
pub const MAX_DEPTH: usize = 200;

/// Chains (sums, products) longer than this are built as balanced trees.
const BALANCE_FROM: usize = 64;

/// `items` (an operator before each but the first) as a balanced tree; the
/// operators are applied as in a left-to-right chain (`a - b` is `a + (-b)`,
/// `a / b` is `a * (1 / b)`).
fn balanced(first: Ast, rest: Vec<(BinOp, Ast)>, unit: BinOp) -> Ast {
    let mut items = vec![first];
    for (op, a) in rest {
        let span = a.span;
        items.push(match op {
            BinOp::Sub => Ast { kind: AstKind::Neg(Box::new(a)), span },
            BinOp::Div => Ast {
                kind: AstKind::Bin(BinOp::Div, Box::new(Ast { kind: AstKind::Num(1.0), span }), Box::new(a)),
                span,
            },
            _ => a,
        });
    }
    while items.len() > 1 {
        let mut next = Vec::with_capacity(items.len().div_ceil(2));
        let mut it = items.into_iter();
        while let Some(a) = it.next() {
            match it.next() {
                Some(b) => {
                    let span = a.span.join(b.span);
                    next.push(Ast { kind: AstKind::Bin(unit, Box::new(a), Box::new(b)), span });
                }
                None => next.push(a),
            }
        }
        items = next;
    }
    items.pop().expect("a chain has at least one operand")
}

/// Parses one expression; the whole text must be consumed.
pub fn parse_expr(src: &str) -> Result<Ast, SyntaxError> {
    let mut lex = Lexer { src, pos: 0 };
    let (tok, span) = lex.next_token()?;
    let mut p = Parser { lex, tok, span, depth: 0 };
    if p.tok == Tok::End {
        return Err(SyntaxError { offset: 0, message: "empty expression".into() });
    }
    let e = p.expr()?;
    if p.tok != Tok::End {
        return Err(SyntaxError {
            offset: p.span.start,
            message: format!("unexpected {} after a complete expression", describe(&p.tok)),
        });
    }
    Ok(e)
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number `{v}`"),
        Tok::Ident(s) => format!("name `{s}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::End => "end of expression".into(),
    }
}

impl<'a> Parser<'a> {
    fn bump(&mut self) -> Result<(), SyntaxError> {
        let (t, s) = self.lex.next_token()?;
        self.tok = t;
        self.span = s;
        Ok(())
    }

    fn expect(&mut self, c: char) -> Result<Span, SyntaxError> {
        if self.tok == Tok::Op(c) {
            let s = self.span;
            self.bump()?;
            Ok(s)
        } else {
            Err(SyntaxError {
                offset: self.span.start,
                message: format!("expected `{c}`, found {}", describe(&self.tok)),
            })
        }
    }

    /// One level deeper, or the error at the current token.
    fn enter(&mut self) -> Result<(), SyntaxError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(SyntaxError {
                offset: self.span.start,
                message: format!(
                    "the expression is nested more than {MAX_DEPTH} levels deep here (parentheses, calls, signs or powers)"
                ),
            });
        }
        Ok(())
    }

    /// A left-associative chain of `ops` over `operand`: the usual left-deep
    /// tree while short, a balanced one when long.
    fn chain(
        &mut self,
        ops: [(char, BinOp); 2],
        unit: BinOp,
        operand: fn(&mut Self) -> Result<Ast, SyntaxError>,
    ) -> Result<Ast, SyntaxError> {
        let first = operand(self)?;
        let mut rest = Vec::new();
        loop {
            let op = match self.tok {
                Tok::Op(c) if c == ops[0].0 => ops[0].1,
                Tok::Op(c) if c == ops[1].0 => ops[1].1,
                _ => break,
            };
            self.bump()?;
            rest.push((op, operand(self)?));
        }
        if rest.len() + 1 > BALANCE_FROM {
            return Ok(balanced(first, rest, unit));
        }
        Ok(rest.into_iter().fold(first, |lhs, (op, rhs)| {
            let span = lhs.span.join(rhs.span);
            Ast { kind: AstKind::Bin(op, Box::new(lhs), Box::new(rhs)), span }
        }))
    }

    fn expr(&mut self) -> Result<Ast, SyntaxError> {
        self.chain([('+', BinOp::Add), ('-', BinOp::Sub)], BinOp::Add, Self::term)
    }

    fn term(&mut self) -> Result<Ast, SyntaxError> {
        self.chain([('*', BinOp::Mul), ('/', BinOp::Div)], BinOp::Mul, Self::unary)
    }

    fn unary(&mut self) -> Result<Ast, SyntaxError> {
        self.enter()?;
        let r = self.unary_inner();
        self.depth -= 1;
        r
    }

    fn unary_inner(&mut self) -> Result<Ast, SyntaxError> {
        match self.tok {
            Tok::Op('-') => {
                let s = self.span;
                self.bump()?;
                let inner = self.unary()?;
                let span = s.join(inner.span);
                Ok(Ast { kind: AstKind::Neg(Box::new(inner)), span })
            }
            Tok::Op('+') => {
                self.bump()?;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Ast, SyntaxError> {
        let base = self.atom()?;
        if self.tok == Tok::Op('^') {
            self.bump()?;
            let exp = self.unary()?;
            let span = base.span.join(exp.span);
            return Ok(Ast { kind: AstKind::Bin(BinOp::Pow, Box::new(base), Box::new(exp)), span });
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Ast, SyntaxError> {
        let span = self.span;
        match self.tok.clone() {
            Tok::Num(v) => {
                self.bump()?;
                Ok(Ast { kind: AstKind::Num(v), span })
            }
            Tok::Ident(name) => {
                self.bump()?;
                if self.tok == Tok::Op('(') {
                    self.bump()?;
                    let mut args = vec![self.expr()?];
                    while self.tok == Tok::Op(',') {
                        self.bump()?;
                        args.push(self.expr()?);
                    }
                    let close = self.expect(')')?;
                    Ok(Ast { kind: AstKind::Call(name, span, args), span: span.join(close) })
                } else {
                    Ok(Ast { kind: AstKind::Ident(name), span })
                }
            }
            Tok::Op('(') => {
                self.bump()?;
                let inner = self.expr()?;
                self.expect(')')?;
                Ok(inner)
            }
            t => Err(SyntaxError {
                offset: span.start,
                message: format!("expected a number, a name or `(`, found {}", describe(&t)),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(a: &Ast) -> f64 {
        match &a.kind {
            AstKind::Num(v) => *v,
            AstKind::Neg(x) => -eval(x),
            AstKind::Bin(op, l, r) => {
                let (l, r) = (eval(l), eval(r));
                match op {
                    BinOp::Add => l + r,
                    BinOp::Sub => l - r,
                    BinOp::Mul => l * r,
                    BinOp::Div => l / r,
                    BinOp::Pow => libm::pow(l, r),
                }
            }
            _ => f64::NAN,
        }
    }

    #[test]
    fn precedence_follows_meval() {
        assert_eq!(eval(&parse_expr("-2^2").unwrap()), -4.0);
        assert_eq!(eval(&parse_expr("2^3^2").unwrap()), 512.0);
        assert_eq!(eval(&parse_expr("2^-1").unwrap()), 0.5);
        assert_eq!(eval(&parse_expr("1 - 2 - 3").unwrap()), -4.0);
        assert_eq!(eval(&parse_expr("8 / 4 / 2").unwrap()), 1.0);
        assert_eq!(eval(&parse_expr("2 * -3").unwrap()), -6.0);
        assert_eq!(eval(&parse_expr("1.5e-3 * 2E3").unwrap()), 3.0);
    }

    #[test]
    fn errors_carry_offsets() {
        let e = parse_expr("1 + * 2").unwrap_err();
        assert_eq!(e.offset, 4);
        let e = parse_expr("sqrt(2").unwrap_err();
        assert_eq!(e.offset, 6);
        assert!(parse_expr("  ").is_err());
        assert_eq!(parse_expr("a $ b").unwrap_err().offset, 2);
    }

    #[test]
    fn delayed_call_keeps_its_argument() {
        let a = parse_expr("x1(t - tau)").unwrap();
        match a.kind {
            AstKind::Call(name, _, args) => {
                assert_eq!(name, "x1");
                assert_eq!(args.len(), 1);
            }
            _ => panic!("expected a call"),
        }
    }
}
