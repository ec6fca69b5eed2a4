//! Running the parser and turning its errors into diagnostics.
//!
//! [`parse`] is the crate's entry point. Syntax errors go through one function,
//! [`syntax_error`], with a curated table of friendly token names (Cedar's
//! `ExpectedTokenConfig`): "expected `;` or `}`", never a dump of terminals.

use crate::ast::{Formula, FormulaKind, Interval, Mission, Node};
use crate::lexer::{Fatal, Lexer, Token};
use lalrpop_util::{ErrorRecovery, ParseError};
use missionc_diagnostics::limits::{MAX_DIAGNOSTICS, MAX_FILE_BYTES, MAX_FORMULA_DEPTH};
use missionc_diagnostics::{Code, Diagnostic, Span};
use std::cell::Cell;
use std::rc::Rc;

/// What [`parse`] returns: the AST (absent only when a limit stopped the
/// parser) and every lexical and syntax diagnostic, in source order.
#[derive(Debug)]
pub struct Parsed {
    /// The AST; items that failed to parse are `Item::Error`.
    pub mission: Option<Mission>,
    /// Lexical and syntax diagnostics.
    pub diagnostics: Vec<Diagnostic>,
}

impl Parsed {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Parser state threaded through the grammar's actions.
pub struct State<'s> {
    /// Errors the parser recovered from.
    pub recovered: Vec<ErrorRecovery<usize, Token<'s>, Fatal>>,
    /// Diagnostics raised by actions (formula depth).
    pub diagnostics: Vec<Diagnostic>,
    /// Lexical and syntax errors so far, shared with the lexer, which ends
    /// the input past [`STOP_AFTER_ERRORS`].
    errors: Rc<Cell<usize>>,
}

/// Lexical and syntax errors after which the rest of a file is not read:
/// past [`MAX_DIAGNOSTICS`] none would be shown, and recovering from
/// millions of them (a file of garbage) would cost time and memory per
/// byte for nothing.
pub const STOP_AFTER_ERRORS: usize = MAX_DIAGNOSTICS + 1;

const CUT: u32 = MAX_FORMULA_DEPTH as u32 + 1;

impl<'s> State<'s> {
    fn new(errors: Rc<Cell<usize>>) -> State<'s> {
        State {
            recovered: Vec::new(),
            diagnostics: Vec::new(),
            errors,
        }
    }

    /// Keeps an error the parser recovered from.
    pub fn recover(&mut self, e: ErrorRecovery<usize, Token<'s>, Fatal>) {
        self.errors.set(self.errors.get() + 1);
        self.recovered.push(e);
    }

    /// An atom (depth 1).
    pub fn atom(kind: FormulaKind, span: Span) -> Formula {
        Formula {
            kind,
            span,
            op: span,
            depth: 1,
        }
    }

    /// Builds a node of the given height, or cuts it (reporting once) if it
    /// is deeper than the limit.
    fn node(&mut self, kind: FormulaKind, span: Span, op: Span, depth: u32) -> Formula {
        if depth > MAX_FORMULA_DEPTH as u32 {
            if depth <= CUT {
                // The first node over the limit: its children are within it.
                self.diagnostics.push(
                    Diagnostic::new(
                        Code::FormulaTooDeep,
                        op,
                        format!("formula nested more than {MAX_FORMULA_DEPTH} operators deep"),
                    )
                    .label("the limit is reached here")
                    .help("the fragment needs at most two levels: a temporal operator over a propositional formula"),
                );
            }
            // Children are dropped here, each at most the limit deep.
            drop(kind);
            return Formula {
                kind: FormulaKind::Error,
                span,
                op,
                depth: CUT + 1,
            };
        }
        Formula {
            kind,
            span,
            op,
            depth,
        }
    }

    /// `( f )`: widens the span to the parentheses.
    pub fn paren(&mut self, mut f: Formula, span: Span) -> Formula {
        if f.op == f.span {
            f.op = span;
        }
        f.span = span;
        f
    }

    /// `!f`
    pub fn not(&mut self, op: Span, f: Formula) -> Formula {
        let (span, depth) = (op.to(f.span), f.depth.saturating_add(1));
        self.node(FormulaKind::Not { f: Box::new(f) }, span, op, depth)
    }

    /// `G I f`
    pub fn always(&mut self, op: Span, interval: Option<Node<Interval>>, f: Formula) -> Formula {
        let (span, depth) = (op.to(f.span), f.depth.saturating_add(1));
        self.node(
            FormulaKind::Always {
                interval,
                f: Box::new(f),
            },
            span,
            op,
            depth,
        )
    }

    /// `F I f`
    pub fn eventually(
        &mut self,
        op: Span,
        interval: Option<Node<Interval>>,
        f: Formula,
    ) -> Formula {
        let (span, depth) = (op.to(f.span), f.depth.saturating_add(1));
        self.node(
            FormulaKind::Eventually {
                interval,
                f: Box::new(f),
            },
            span,
            op,
            depth,
        )
    }

    /// `f U I g`
    pub fn until(
        &mut self,
        lhs: Formula,
        op: Span,
        interval: Option<Node<Interval>>,
        rhs: Formula,
    ) -> Formula {
        let (span, depth) = (
            lhs.span.to(rhs.span),
            lhs.depth.max(rhs.depth).saturating_add(1),
        );
        self.node(
            FormulaKind::Until {
                interval,
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            },
            span,
            op,
            depth,
        )
    }

    /// `f -> g`
    pub fn implies(&mut self, lhs: Formula, op: Span, rhs: Formula) -> Formula {
        let (span, depth) = (
            lhs.span.to(rhs.span),
            lhs.depth.max(rhs.depth).saturating_add(1),
        );
        self.node(
            FormulaKind::Implies {
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            },
            span,
            op,
            depth,
        )
    }

    /// `f && g`, appended to `f` when `f` is already a conjunction.
    pub fn and(&mut self, lhs: Formula, op: Span, rhs: Formula) -> Formula {
        self.chain(lhs, op, rhs, true)
    }

    /// `f || g`, appended to `f` when `f` is already a disjunction.
    pub fn or(&mut self, lhs: Formula, op: Span, rhs: Formula) -> Formula {
        self.chain(lhs, op, rhs, false)
    }

    fn chain(&mut self, lhs: Formula, op: Span, rhs: Formula, and: bool) -> Formula {
        let span = lhs.span.to(rhs.span);
        match lhs.kind {
            FormulaKind::And { mut fs } if and && lhs.op != lhs.span => {
                let depth = lhs.depth.max(rhs.depth.saturating_add(1));
                fs.push(rhs);
                self.node(FormulaKind::And { fs }, span, lhs.op, depth)
            }
            FormulaKind::Or { mut fs } if !and && lhs.op != lhs.span => {
                let depth = lhs.depth.max(rhs.depth.saturating_add(1));
                fs.push(rhs);
                self.node(FormulaKind::Or { fs }, span, lhs.op, depth)
            }
            kind => {
                let lhs = Formula { kind, ..lhs };
                let depth = lhs.depth.max(rhs.depth).saturating_add(1);
                let fs = vec![lhs, rhs];
                let kind = if and {
                    FormulaKind::And { fs }
                } else {
                    FormulaKind::Or { fs }
                };
                self.node(kind, span, op, depth)
            }
        }
    }
}

/// The value of a number token (malformed ones, already reported, read as
/// well as they can be, else 0).
pub fn number(text: &str) -> f64 {
    text.parse()
        .or_else(|_| text.trim_end_matches(['e', 'E', '+', '-']).parse())
        .unwrap_or(0.0)
}

/// The content of a string token, quotes removed and escapes resolved
/// (invalid escapes were reported by the lexer and are kept as written).
pub fn unescape(token: &str) -> String {
    let inner = token.strip_prefix('"').unwrap_or(token);
    let inner = inner.strip_suffix('"').unwrap_or(inner);
    let mut out = String::with_capacity(inner.len());
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some(e @ ('"' | '\\')) => out.push(e),
                Some(e) => {
                    out.push('\\');
                    out.push(e);
                }
                None => out.push('\\'),
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Parses a whole mission file.
pub fn parse(source: &str) -> Parsed {
    if source.len() > MAX_FILE_BYTES {
        return Parsed {
            mission: None,
            diagnostics: vec![file_too_large(source.len())],
        };
    }
    let errors = Rc::new(Cell::new(0));
    let mut lexer = Lexer::counting(source, errors.clone(), STOP_AFTER_ERRORS);
    let mut state = State::new(errors);
    let result = crate::parser::MissionParser::new().parse(&mut state, &mut lexer);
    let mut diagnostics = lexer.diagnostics;
    if let Some(at) = lexer.stopped_at {
        // Kept through every later merge (`missionc_diagnostics::finish`).
        diagnostics.push(Diagnostic::new(
            Code::TooManyDiagnostics,
            Span::new(at, at),
            format!(
                "reading stopped after {STOP_AFTER_ERRORS} errors, at byte {at}: the rest of the file was not checked"
            ),
        ));
    }
    finish(source, diagnostics, state, result).into()
}

/// Parses a lone formula (for tests and tools).
pub fn parse_formula(source: &str) -> (Option<Formula>, Vec<Diagnostic>) {
    if source.len() > MAX_FILE_BYTES {
        return (None, vec![file_too_large(source.len())]);
    }
    let errors = Rc::new(Cell::new(0));
    let mut lexer = Lexer::counting(source, errors.clone(), STOP_AFTER_ERRORS);
    let mut state = State::new(errors);
    let result = crate::parser::FormulaParser::new().parse(&mut state, &mut lexer);
    let parsed = finish(source, lexer.diagnostics, state, result);
    (parsed.mission, parsed.diagnostics)
}

/// The diagnostic for a file over [`MAX_FILE_BYTES`].
pub fn file_too_large(len: usize) -> Diagnostic {
    Diagnostic::new(
        Code::FileTooLarge,
        Span::new(0, 0),
        format!("file is {len} bytes, more than the limit of {MAX_FILE_BYTES}"),
    )
    .help("use `grid` items for regular partitions, or split the mission")
}

fn finish<'s, T>(
    source: &str,
    lexical: Vec<Diagnostic>,
    state: State<'s>,
    result: Result<T, ParseError<usize, Token<'s>, Fatal>>,
) -> ParsedOf<T> {
    let mut diagnostics = lexical;
    diagnostics.extend(state.diagnostics);
    for rec in state.recovered {
        diagnostics.extend(syntax_error(source, rec.error));
    }
    let value = match result {
        Ok(v) => Some(v),
        Err(e) => {
            diagnostics.extend(syntax_error(source, e));
            None
        }
    };
    ParsedOf {
        mission: value,
        diagnostics: missionc_diagnostics::finish(diagnostics, source),
    }
}

/// [`Parsed`] over any start symbol.
#[derive(Debug)]
pub struct ParsedOf<T> {
    /// The parsed value.
    pub mission: Option<T>,
    /// Diagnostics.
    pub diagnostics: Vec<Diagnostic>,
}

impl From<ParsedOf<Mission>> for Parsed {
    fn from(p: ParsedOf<Mission>) -> Parsed {
        Parsed {
            mission: p.mission,
            diagnostics: p.diagnostics,
        }
    }
}

/// Friendly names of terminals, as they appear in `expected` lists.
fn friendly(terminal: &str) -> String {
    match terminal {
        "\"name\"" => "a name".into(),
        "\"number\"" => "a number".into(),
        "\"string\"" => "a string".into(),
        "\"invalid\"" => String::new(),
        t => format!("`{}`", t.trim_matches('"')),
    }
}

const FORMULA_START: &[&str] = &[
    "\"(\"",
    "\"!\"",
    "\"G\"",
    "\"F\"",
    "\"true\"",
    "\"false\"",
    "\"name\"",
];
const ITEM_START: &[&str] = &[
    "\"mission\"",
    "\"region\"",
    "\"grid\"",
    "\"label\"",
    "\"transition\"",
    "\"adjacency\"",
    "\"overapprox\"",
    "\"dynamics\"",
    "\"agent\"",
    "\"operator\"",
    "\"simulation\"",
];
const FIELD_START: &[&str] = &["\"name\"", "\"dynamics\"", "\"hard\"", "\"soft\""];

/// Turns an `expected` list into "`;` or `}`", grouping the long lists.
fn expected_list(expected: &[String]) -> String {
    let has_all = |group: &[&str]| group.iter().all(|g| expected.iter().any(|e| e == g));
    let mut groups: Vec<String> = Vec::new();
    let mut rest: Vec<&str> = expected.iter().map(String::as_str).collect();
    let mut take = |group: &[&str], name: &str, rest: &mut Vec<&str>| {
        if has_all(group) {
            rest.retain(|e| !group.contains(e));
            groups.push(name.to_string());
        }
    };
    take(ITEM_START, "an item (`region`, `agent`, …)", &mut rest);
    take(FORMULA_START, "a formula", &mut rest);
    take(FIELD_START, "a field", &mut rest);
    let mut names: Vec<String> = groups;
    names.extend(rest.iter().map(|t| friendly(t)).filter(|s| !s.is_empty()));
    const SHOWN: usize = 8;
    let more = names.len() > SHOWN;
    names.truncate(SHOWN);
    match names.len() {
        0 => "something else".into(),
        1 => names.remove(0),
        n => {
            let last = names.remove(n - 1);
            let joined = names.join(", ");
            if more {
                format!("one of {joined}, {last}, …")
            } else if n == 2 {
                format!("{joined} or {last}")
            } else {
                format!("one of {joined} or {last}")
            }
        }
    }
}

fn describe(token: &Token<'_>, text: &str) -> String {
    match token {
        Token::Ident(n) => format!("name `{n}`"),
        Token::Number(n) => format!("number `{n}`"),
        Token::Str(_) => "a string".into(),
        t if t.is_keyword() => format!("keyword `{text}`"),
        _ => format!("`{text}`"),
    }
}

/// The one conversion from a parse error to diagnostics (none for errors at a
/// token the lexer already reported).
pub fn syntax_error(
    source: &str,
    error: ParseError<usize, Token<'_>, Fatal>,
) -> Option<Diagnostic> {
    match error {
        ParseError::User { error } => Some(error.0),
        ParseError::InvalidToken { location } => Some(Diagnostic::new(
            Code::UnexpectedCharacter,
            Span::new(location, location + 1),
            "invalid token",
        )),
        ParseError::UnrecognizedEof { location, expected } => Some(
            Diagnostic::new(
                Code::UnexpectedEof,
                Span::new(location, location),
                format!(
                    "unexpected end of file, expected {}",
                    expected_list(&expected)
                ),
            )
            .label("the file ends here")
            .help(eof_help(&expected)),
        ),
        ParseError::UnrecognizedToken {
            token: (l, tok, r),
            expected,
        } => {
            if tok == Token::Invalid {
                return None;
            }
            let text = source.get(l..r).unwrap_or("");
            let span = Span::new(l, r);
            let only_names = !expected.is_empty() && expected.iter().all(|e| e == "\"name\"");
            if tok.is_keyword() && only_names {
                return Some(
                    Diagnostic::new(
                        Code::ReservedWord,
                        span,
                        format!("`{text}` is a reserved word"),
                    )
                    .label("reserved words cannot be names")
                    .help(format!("rename it, for example `{text}_1`")),
                );
            }
            let mut d = Diagnostic::new(
                Code::UnexpectedToken,
                span,
                format!(
                    "unexpected {}, expected {}",
                    describe(&tok, text),
                    expected_list(&expected)
                ),
            )
            .label("unexpected here");
            d.help = token_help(&tok, text, &expected);
            // LTL's next, as Spot and NuSMV write it: `X p`.
            let before = source.get(..l).unwrap_or("").trim_end();
            let word_x = before.ends_with('X')
                && !before[..before.len() - 1]
                    .chars()
                    .next_back()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_');
            if word_x {
                d.help = Some(
                    "`X` (next) is not part of the fragment: MITL runs in dense time, with no next step; bound the time instead, as in `F[0, 1] p`".into(),
                );
            }
            Some(d)
        }
        ParseError::ExtraToken { token: (l, tok, r) } => {
            if tok == Token::Invalid {
                return None;
            }
            let text = source.get(l..r).unwrap_or("");
            Some(
                Diagnostic::new(
                    Code::UnexpectedToken,
                    Span::new(l, r),
                    format!("unexpected {}", describe(&tok, text)),
                )
                .label("nothing more was expected"),
            )
        }
    }
}

fn eof_help(expected: &[String]) -> String {
    if expected.iter().any(|e| e == "\"}\"") {
        "a block is not closed: add `}`".into()
    } else if expected.iter().any(|e| e == "\";\"") {
        "add `;` at the end of the item".into()
    } else {
        "the last item is incomplete".into()
    }
}

fn token_help(tok: &Token<'_>, text: &str, expected: &[String]) -> Option<String> {
    let expects = |t: &str| expected.iter().any(|e| e.trim_matches('"') == t);
    if tok.is_item_keyword() && expects("}") {
        return Some(format!("is a `}}` missing before this `{text}`?"));
    }
    if tok.starts_formula() && expects("number") && !expects("(") {
        return Some("formula fields are written with a colon, as in `hard: G !red;`".into());
    }
    if expects(",") && matches!(tok, Token::Ident(_) | Token::Number(_)) {
        return Some("separate the items of a list with `,`".into());
    }
    if expects(";") && !matches!(tok, Token::Semi) && expected.len() <= 4 {
        return Some("add `;` at the end of the previous item or field".into());
    }
    if tok.is_keyword() && expects("name") {
        return Some(format!("`{text}` is a reserved word and cannot be a name"));
    }
    if matches!(tok, Token::Eq) && expects(":") {
        return Some("formula fields are written `hard: …;` with a colon".into());
    }
    None
}
