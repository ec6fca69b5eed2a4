//! Text to AST for `.mission` files: the logos lexer ([`lexer`]), the lalrpop
//! grammar (`parser.lalrpop`), the AST ([`ast`]) and the conversion of parse
//! errors into diagnostics ([`parse`]).
//!
//! This crate never depends on the compiler: it knows the syntax only. Every
//! AST node carries a span; every syntax error of a file is reported, not
//! only the first.

pub mod ast;
pub mod lexer;
pub mod parse;

#[allow(clippy::all, missing_docs, unused)]
mod parser {
    include!(concat!(env!("OUT_DIR"), "/parser.rs"));
}

pub use parse::{parse, parse_formula, Parsed};
