//! Semantic tokens: operators, keywords, names and numbers.

use crate::analysis::Analysis;
use crate::index::Symbol;
use lsp_types as lsp;
use missionc_grammar::lexer::{Lexer, Token};

/// The semantic token types, in legend order.
pub const TOKEN_TYPES: [lsp::SemanticTokenType; 5] = [
    lsp::SemanticTokenType::OPERATOR,
    lsp::SemanticTokenType::KEYWORD,
    lsp::SemanticTokenType::NUMBER,
    lsp::SemanticTokenType::VARIABLE,
    lsp::SemanticTokenType::ENUM_MEMBER,
];

/// The semantic token modifiers, in legend order: `temporal` marks the MITL
/// operators (`G`, `F`, `U` and their aliases).
pub fn token_modifiers() -> Vec<lsp::SemanticTokenModifier> {
    vec![lsp::SemanticTokenModifier::new("temporal")]
}

/// Semantic tokens of the formulas: boolean and temporal operators (the
/// latter with the `temporal` modifier), `true`/`false`/`inf`, interval
/// numbers, and propositions as regions or labels.
pub fn semantic_tokens(a: &Analysis) -> lsp::SemanticTokens {
    let text = a.lines.text();
    let mut data = Vec::new();
    let (mut line, mut col) = (0u32, 0u32);
    for f in &a.index.formulas {
        let Some(src) = text.get(f.start..f.end) else {
            continue;
        };
        for (s, tok, e) in Lexer::new(src).flatten() {
            let (ty, modifiers) = match tok {
                Token::Always | Token::Eventually | Token::Until => (0, 1),
                Token::Not | Token::And | Token::Or | Token::Implies | Token::Le => (0, 0),
                Token::True | Token::False | Token::Inf => (1, 0),
                Token::Number(_) => (2, 0),
                Token::Ident(_) => match a.index.at(f.start + s).map(|o| o.symbol) {
                    Some(Symbol::Label(_)) => (4, 0),
                    Some(_) => (3, 0),
                    None => continue,
                },
                _ => continue,
            };
            let (l, c) = a.lines.line_utf16(f.start + s);
            let (l, c) = (l as u32, c as u32);
            let length = src[s..e].encode_utf16().count() as u32;
            let delta_line = l - line;
            let delta_start = if delta_line == 0 { c - col } else { c };
            data.push(lsp::SemanticToken {
                delta_line,
                delta_start,
                length,
                token_type: ty,
                token_modifiers_bitset: modifiers,
            });
            (line, col) = (l, c);
        }
    }
    lsp::SemanticTokens {
        result_id: None,
        data,
    }
}
