//! The lexer: logos tokens, wrapped so that the parser never sees an error.
//!
//! Why this shape: lalrpop's error recovery only works on *parser* errors, so
//! every lexical problem is recorded here as a [`Diagnostic`] and the parser
//! gets a token it can recover from (`Invalid` for a stray character, a
//! `Number` for a malformed number, a `Str` for an unterminated string).
//! Nested block comments and strings are scanned by hand because logos
//! regexes cannot count nesting or report where an escape went wrong.
//!
//! The wrapper also enforces the two limits that bound the parser's own stack:
//! bracket nesting ([`MAX_NESTING_DEPTH`]) and operators per formula
//! ([`MAX_FORMULA_OPERATORS`]). Exceeding either is fatal: the wrapper yields
//! the parser's `User` error and the rest of the file is not read.

use logos::Logos;
use missionc_diagnostics::limits::{MAX_FORMULA_OPERATORS, MAX_NESTING_DEPTH};
use missionc_diagnostics::{Code, Diagnostic, Span};
use std::cell::Cell;
use std::rc::Rc;

/// A token of the `.mission` language. Aliases (`□` for `G`, …) map to the
/// same variant as the word they stand for.
#[derive(Logos, Clone, Debug, PartialEq)]
#[logos(skip r"[ \t\r\n\f\u{FEFF}]+")]
#[logos(skip(r"//[^\n]*", allow_greedy = true))]
pub enum Token<'s> {
    /// `mission`
    #[token("mission")]
    Mission,
    /// `region`
    #[token("region")]
    Region,
    /// `grid`
    #[token("grid")]
    Grid,
    /// `map`
    #[token("map")]
    Map,
    /// `label`
    #[token("label")]
    Label,
    /// `transition`
    #[token("transition")]
    Transition,
    /// `adjacency`
    #[token("adjacency")]
    Adjacency,
    /// `overapprox`
    #[token("overapprox")]
    Overapprox,
    /// `dynamics`
    #[token("dynamics")]
    Dynamics,
    /// `agent`
    #[token("agent")]
    Agent,
    /// `operator`
    #[token("operator")]
    Operator,
    /// `simulation`
    #[token("simulation")]
    Simulation,
    /// `box`
    #[token("box")]
    Box,
    /// `divide`
    #[token("divide")]
    Divide,
    /// `auto`
    #[token("auto")]
    Auto,
    /// `explicit`
    #[token("explicit")]
    Explicit,
    /// `hard`
    #[token("hard")]
    Hard,
    /// `soft`
    #[token("soft")]
    Soft,
    /// `G`, `always`, `□`, and Spot's/NuSMV's `[]`
    #[token("G", priority = 5)]
    #[token("always")]
    #[token("□")]
    #[token("[]")]
    Always,
    /// `F`, `eventually`, `◇`, and Spot's/NuSMV's `<>`
    #[token("F", priority = 5)]
    #[token("eventually")]
    #[token("◇")]
    #[token("<>")]
    Eventually,
    /// `U`, `until`
    #[token("U", priority = 5)]
    #[token("until")]
    Until,
    /// `true`
    #[token("true")]
    True,
    /// `false`
    #[token("false")]
    False,
    /// `inf`, `∞`
    #[token("inf")]
    #[token("∞")]
    Inf,
    /// An identifier.
    #[regex("[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'s str),
    /// A number, with an optional leading minus.
    #[regex(r"-?[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?")]
    Number(&'s str),
    /// A malformed number (`.5`, `1e`): reported, then parsed as a number.
    #[regex(r"-?\.[0-9]+([eE][+-]?[0-9]+)?")]
    #[regex(r"-?[0-9]+(\.[0-9]+)?[eE][+-]?")]
    BadNumber(&'s str),
    /// A string literal, quotes included (scanned by the wrapper).
    Str(&'s str),
    /// `"`: the wrapper scans the rest of the string.
    #[token("\"")]
    Quote,
    /// `/*`: the wrapper skips the (nested) comment.
    #[token("/*")]
    CommentStart,
    /// `*/` outside a comment.
    #[token("*/")]
    CommentEnd,
    /// `;`
    #[token(";")]
    Semi,
    /// `:`
    #[token(":")]
    Colon,
    /// `,`
    #[token(",")]
    Comma,
    /// `=`
    #[token("=")]
    Eq,
    /// `..`
    #[token("..")]
    DotDot,
    /// `(`
    #[token("(")]
    LParen,
    /// `)`
    #[token(")")]
    RParen,
    /// `[`
    #[token("[")]
    LBracket,
    /// `]`
    #[token("]")]
    RBracket,
    /// `{`
    #[token("{")]
    LBrace,
    /// `}`
    #[token("}")]
    RBrace,
    /// `->`, `→`
    #[token("->")]
    #[token("→")]
    Implies,
    /// `<->`
    #[token("<->")]
    BothWays,
    /// `||`, `∨`
    #[token("||")]
    #[token("∨")]
    Or,
    /// `&&`, `∧`
    #[token("&&")]
    #[token("∧")]
    And,
    /// `!`, `¬`
    #[token("!")]
    #[token("¬")]
    Not,
    /// `<=`, `≤`
    #[token("<=")]
    #[token("≤")]
    Le,
    /// Input the lexer could not read (already reported).
    Invalid,
}

impl Token<'_> {
    /// Whether the token is a reserved word.
    pub fn is_keyword(&self) -> bool {
        use Token::*;
        matches!(
            self,
            Mission
                | Region
                | Grid
                | Map
                | Label
                | Transition
                | Adjacency
                | Overapprox
                | Dynamics
                | Agent
                | Operator
                | Simulation
                | Box
                | Divide
                | Auto
                | Explicit
                | Hard
                | Soft
                | Always
                | Eventually
                | Until
                | True
                | False
                | Inf
        )
    }

    /// Whether the token starts a top-level item.
    pub fn is_item_keyword(&self) -> bool {
        use Token::*;
        matches!(
            self,
            Mission
                | Region
                | Grid
                | Map
                | Label
                | Transition
                | Adjacency
                | Overapprox
                | Agent
                | Operator
                | Simulation
        )
    }

    /// Whether the token can only start a formula (not a value).
    pub fn starts_formula(&self) -> bool {
        use Token::*;
        matches!(self, Always | Eventually | Not | True | False | LParen)
    }

    fn is_operator(&self) -> bool {
        use Token::*;
        matches!(self, Always | Eventually | Until | Implies | Or | And | Not)
    }
}

/// The reserved words (LANGUAGE.md, "Lexical"): one list for the lexer's
/// keyword tokens, the docs and `explain`.
pub const RESERVED_WORDS: &[&str] = &[
    "mission",
    "region",
    "grid",
    "map",
    "label",
    "transition",
    "adjacency",
    "overapprox",
    "dynamics",
    "agent",
    "operator",
    "simulation",
    "box",
    "divide",
    "auto",
    "explicit",
    "hard",
    "soft",
    "G",
    "F",
    "U",
    "always",
    "eventually",
    "until",
    "true",
    "false",
    "inf",
];

/// A limit that stops lexing (the parser's `User` error).
#[derive(Clone, Debug, PartialEq)]
pub struct Fatal(pub Diagnostic);

/// The token stream the parser reads: `(start, token, end)` triples.
pub struct Lexer<'s> {
    inner: logos::Lexer<'s, Token<'s>>,
    source: &'s str,
    /// Lexical diagnostics, in source order.
    pub diagnostics: Vec<Diagnostic>,
    depth: usize,
    operators: usize,
    done: bool,
    /// Errors so far, lexical and (when the parser shares the counter)
    /// syntactic; past `stop_after` the input ends.
    errors: Rc<Cell<usize>>,
    stop_after: usize,
    /// Where the input was cut short by `stop_after`, if it was.
    pub stopped_at: Option<usize>,
}

impl<'s> Lexer<'s> {
    /// A lexer over `source`.
    pub fn new(source: &'s str) -> Lexer<'s> {
        Lexer::counting(source, Rc::new(Cell::new(0)), usize::MAX)
    }

    /// A lexer that counts its errors in `errors` (with the parser's) and
    /// ends the input once they pass `stop_after`.
    pub fn counting(source: &'s str, errors: Rc<Cell<usize>>, stop_after: usize) -> Lexer<'s> {
        Lexer {
            inner: Token::lexer(source),
            source,
            diagnostics: Vec::new(),
            depth: 0,
            operators: 0,
            done: false,
            errors,
            stop_after,
            stopped_at: None,
        }
    }

    fn report(&mut self, code: Code, span: Span, message: impl Into<String>) -> &mut Diagnostic {
        self.errors.set(self.errors.get() + 1);
        self.diagnostics.push(Diagnostic::new(code, span, message));
        let last = self.diagnostics.len() - 1;
        &mut self.diagnostics[last]
    }

    /// Skips a nested block comment whose `/*` was just read.
    fn block_comment(&mut self, open: Span) {
        let rest = self.inner.remainder().as_bytes();
        let mut depth = 1usize;
        let mut i = 0;
        while i < rest.len() {
            if rest[i] == b'/' && rest.get(i + 1) == Some(&b'*') {
                depth += 1;
                i += 2;
            } else if rest[i] == b'*' && rest.get(i + 1) == Some(&b'/') {
                depth -= 1;
                i += 2;
                if depth == 0 {
                    self.inner.bump(i);
                    return;
                }
            } else {
                i += 1;
            }
        }
        self.inner.bump(rest.len());
        let d = self.report(
            Code::UnterminatedComment,
            open,
            "unterminated block comment",
        );
        d.primary.message = "this comment is never closed".into();
        d.help = Some(if depth > 1 {
            format!("comments nest: add {depth} `*/` to close it and the comments inside it")
        } else {
            "add `*/` where the comment should end".into()
        });
    }

    /// Scans a string whose opening quote was just read; returns its span.
    fn string(&mut self, start: usize) -> Span {
        let rest = self.inner.remainder();
        let mut chars = rest.char_indices();
        while let Some((i, c)) = chars.next() {
            match c {
                '"' => {
                    self.inner.bump(i + 1);
                    return Span::new(start, start + 1 + i + 1);
                }
                '\n' | '\r' => break,
                '\\' => match chars.next() {
                    Some((_, '"' | '\\')) => {}
                    Some((_, e)) if e != '\n' && e != '\r' => {
                        let at = start + 1 + i;
                        let len = 1 + e.len_utf8();
                        self.report(
                            Code::InvalidEscape,
                            Span::new(at, at + len),
                            format!("invalid escape `\\{e}`"),
                        )
                        .help =
                            Some("only `\\\"` and `\\\\` are escapes; write paths with `/`".into());
                    }
                    _ => break,
                },
                _ => {}
            }
        }
        // Unterminated: up to the end of the line.
        let len = rest.find(['\n', '\r']).unwrap_or(rest.len());
        self.inner.bump(len);
        let span = Span::new(start, start + 1 + len);
        let d = self.report(
            Code::UnterminatedString,
            Span::new(start, start + 1),
            "unterminated string",
        );
        d.primary.message = "this string is never closed".into();
        d.help = Some("add a closing `\"` on the same line".into());
        span
    }

    fn fatal(&mut self, code: Code, span: Span, message: String, help: String) -> Fatal {
        self.done = true;
        Fatal(Diagnostic::new(code, span, message).help(help))
    }
}

/// One item of the stream lalrpop consumes.
pub type Spanned<'s> = Result<(usize, Token<'s>, usize), Fatal>;

impl<'s> Iterator for Lexer<'s> {
    type Item = Spanned<'s>;

    fn next(&mut self) -> Option<Spanned<'s>> {
        if self.done {
            return None;
        }
        if self.errors.get() > self.stop_after {
            self.done = true;
            self.stopped_at = Some(self.inner.span().end);
            return None;
        }
        loop {
            let tok = self.inner.next()?;
            let span: Span = self.inner.span().into();
            let tok = match tok {
                Ok(Token::CommentStart) => {
                    self.block_comment(span);
                    continue;
                }
                Ok(Token::Quote) => {
                    let s = self.string(span.start);
                    return Some(Ok((
                        s.start,
                        Token::Str(&self.source[s.start..s.end]),
                        s.end,
                    )));
                }
                Ok(Token::CommentEnd) => {
                    self.report(Code::UnexpectedCharacter, span, "`*/` outside a comment")
                        .help = Some("remove it, or open the comment with `/*`".into());
                    Token::Invalid
                }
                Ok(Token::BadNumber(text)) => {
                    let help = if text.trim_start_matches('-').starts_with('.') {
                        format!("write `{}`", text.replacen('.', "0.", 1))
                    } else {
                        "an exponent needs digits, as in `1e-3`".to_string()
                    };
                    self.report(
                        Code::MalformedNumber,
                        span,
                        format!("malformed number `{text}`"),
                    )
                    .help = Some(help);
                    Token::Number(text)
                }
                Ok(t) => t,
                Err(()) => {
                    let text = &self.source[span.start..span.end];
                    let shown = text
                        .chars()
                        .next()
                        .map(|c| c.escape_debug().to_string())
                        .unwrap_or_default();
                    let help = match text.chars().next() {
                        Some('.') => Some(
                            "a number must start with a digit; ranges are written `..`".to_string(),
                        ),
                        Some('&') => Some("conjunction is `&&` (or `∧`)".to_string()),
                        Some('|') => Some("disjunction is `||` (or `∨`)".to_string()),
                        Some('-') => Some(
                            "implication is `->`; a negative number is written `-2.0`".to_string(),
                        ),
                        Some('#') => Some("comments start with `//`".to_string()),
                        Some('<') => Some(
                            "write `<=` for an upper bound, `<->` for a two-way transition"
                                .to_string(),
                        ),
                        _ => None,
                    };
                    let d = self.report(
                        Code::UnexpectedCharacter,
                        span,
                        format!("unexpected character `{shown}`"),
                    );
                    d.help = help;
                    Token::Invalid
                }
            };
            match tok {
                Token::LParen | Token::LBracket | Token::LBrace => {
                    self.depth += 1;
                    if self.depth > MAX_NESTING_DEPTH {
                        return Some(Err(self.fatal(
                            Code::NestingTooDeep,
                            span,
                            format!("brackets nested more than {MAX_NESTING_DEPTH} deep"),
                            "flatten the expression; the rest of the file was not read".into(),
                        )));
                    }
                }
                Token::RParen | Token::RBracket | Token::RBrace => {
                    self.depth = self.depth.saturating_sub(1)
                }
                _ => {}
            }
            if matches!(tok, Token::Semi | Token::LBrace | Token::RBrace) {
                self.operators = 0;
            } else if tok.is_operator() {
                self.operators += 1;
                if self.operators > MAX_FORMULA_OPERATORS {
                    return Some(Err(self.fatal(
                        Code::FormulaTooLarge,
                        span,
                        format!("formula has more than {MAX_FORMULA_OPERATORS} operators"),
                        "split the specification; the rest of the file was not read".into(),
                    )));
                }
            }
            return Some(Ok((span.start, tok, span.end)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reserved_word_list_is_the_lexer_keywords() {
        for w in RESERVED_WORDS {
            let tok = Lexer::new(w).next();
            assert!(
                matches!(&tok, Some(Ok((_, t, _))) if t.is_keyword()),
                "{w}: {tok:?}"
            );
        }
        // And every keyword token of the lexer is in the list (read from
        // this file's `#[token("…")]` attributes: the one source).
        let source = include_str!("lexer.rs");
        let mut tokens = 0;
        for part in source.split("#[token(\"").skip(1) {
            let word = &part[..part.find('"').unwrap_or(0)];
            if !word.is_empty() && word.chars().all(|c| c.is_ascii_alphabetic()) {
                tokens += 1;
                assert!(
                    RESERVED_WORDS.contains(&word),
                    "keyword `{word}` is not reserved"
                );
            }
        }
        assert_eq!(
            tokens,
            RESERVED_WORDS.len(),
            "a reserved word without a token"
        );
        // And a name that merely starts like one is a name.
        assert!(matches!(
            Lexer::new("Gx").next(),
            Some(Ok((_, Token::Ident("Gx"), _)))
        ));
    }
}
