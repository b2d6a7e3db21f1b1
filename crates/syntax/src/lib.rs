//! The front end of the TSC specification language: lexer, parser and syntax tree.
//!
//! [`parse`] turns the text of a `.tsc` file into a [`ast::SpecFile`] plus every syntax
//! error in it. It never panics and never recurses deeper than [`parser::MAX_DEPTH`];
//! names are resolved and types checked later, by `tscx-model`.

pub mod ast;
pub mod lexer;
pub mod parser;

pub use parser::parse;
