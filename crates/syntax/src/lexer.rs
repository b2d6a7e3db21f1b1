//! Tokens of the `.tsc` language. The lexer never fails: characters it does not know become
//! [`Tok::Unknown`] tokens, which the parser reports with their position.

use tscx_reporting::Span;

/// A token of the language.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// A name or keyword.
    Ident(String),
    /// A number.
    Number(f64),
    /// A string in double quotes.
    Str(String),
    /// A string literal missing its closing quote.
    UnterminatedStr,
    /// `{`
    LBrace,
    /// `}`
    RBrace,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `[`
    LBracket,
    /// `]`
    RBracket,
    /// `,`
    Comma,
    /// `;` (sequence of nodes)
    Semi,
    /// `:`
    Colon,
    /// `.`
    Dot,
    /// `..` (a lane between two line anchors)
    DotDot,
    /// `=` in declarations
    Assign,
    /// `==` or `=` in comparisons
    Eq,
    /// `!=`, `≠`
    Ne,
    /// `<`
    Lt,
    /// `<=`, `≤`
    Le,
    /// `>`
    Gt,
    /// `>=`, `≥`
    Ge,
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `/`
    Slash,
    /// `->` (a distance line)
    Arrow,
    /// `&&`, `∧`
    And,
    /// `||`, `∨`
    Or,
    /// `!`, `¬`
    Not,
    /// `∅` (no object in a region)
    Empty,
    /// `|`
    Bar,
    /// `&`
    Amp,
    /// A character the language does not use.
    Unknown(char),
    /// The end of the file.
    Eof,
}

impl Tok {
    /// How the token is named in "expected …, found …" messages.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Number(n) => format!("number `{n}`"),
            Tok::Str(_) => "a string".into(),
            Tok::UnterminatedStr => "an unterminated string".into(),
            Tok::Unknown(c) => format!("character `{c}`"),
            Tok::Eof => "end of file".into(),
            other => format!("`{}`", other.symbol()),
        }
    }

    fn symbol(&self) -> &'static str {
        match self {
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBracket => "[",
            Tok::RBracket => "]",
            Tok::Comma => ",",
            Tok::Semi => ";",
            Tok::Colon => ":",
            Tok::Dot => ".",
            Tok::DotDot => "..",
            Tok::Assign => "=",
            Tok::Eq => "==",
            Tok::Ne => "!=",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Arrow => "->",
            Tok::And => "∧",
            Tok::Or => "∨",
            Tok::Not => "¬",
            Tok::Empty => "∅",
            Tok::Bar => "|",
            Tok::Amp => "&",
            _ => "?",
        }
    }
}

/// A token and where it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// The token.
    pub tok: Tok,
    /// Where it is written.
    pub span: Span,
    /// The first token on its line: elements and items may start here.
    pub line_start: bool,
}

/// The tokens of a file, ending with `Eof`; comments and white space left out.
pub fn lex(src: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let bytes = src.as_bytes();
    let mut i = 0;
    let mut line_start = true;
    while i < bytes.len() {
        let c = match src[i..].chars().next() {
            Some(c) => c,
            None => break,
        };
        if c == '\n' {
            line_start = true;
            i += 1;
            continue;
        }
        if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        }
        if src[i..].starts_with("//") || c == '#' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        let start = i;
        let tok = if c.is_alphabetic() || c == '_' {
            let mut j = i;
            for ch in src[i..].chars() {
                if ch.is_alphanumeric() || ch == '_' {
                    j += ch.len_utf8();
                } else {
                    break;
                }
            }
            i = j;
            Tok::Ident(src[start..j].to_string())
        } else if c.is_ascii_digit() {
            let mut j = i;
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            // A fraction, but not the range operator `..`.
            if j + 1 < bytes.len() && bytes[j] == b'.' && bytes[j + 1].is_ascii_digit() {
                j += 1;
                while j < bytes.len() && bytes[j].is_ascii_digit() {
                    j += 1;
                }
            }
            if j < bytes.len() && (bytes[j] == b'e' || bytes[j] == b'E') {
                let mut k = j + 1;
                if k < bytes.len() && (bytes[k] == b'+' || bytes[k] == b'-') {
                    k += 1;
                }
                if k < bytes.len() && bytes[k].is_ascii_digit() {
                    while k < bytes.len() && bytes[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            i = j;
            match src[start..j].parse::<f64>() {
                Ok(n) if n.is_finite() => Tok::Number(n),
                _ => Tok::Unknown(c),
            }
        } else if c == '"' {
            let mut j = i + 1;
            let mut s = String::new();
            let mut closed = false;
            while j < bytes.len() {
                let ch = match src[j..].chars().next() {
                    Some(ch) => ch,
                    None => break,
                };
                j += ch.len_utf8();
                match ch {
                    '"' => {
                        closed = true;
                        break;
                    }
                    '\\' => {
                        if let Some(e) = src[j..].chars().next() {
                            j += e.len_utf8();
                            s.push(match e {
                                'n' => '\n',
                                't' => '\t',
                                other => other,
                            });
                        }
                    }
                    '\n' => break,
                    other => s.push(other),
                }
            }
            i = j;
            if closed {
                Tok::Str(s)
            } else {
                Tok::UnterminatedStr
            }
        } else {
            let two = src.get(i..i + 2).unwrap_or("");
            let (tok, len) = match two {
                ".." => (Tok::DotDot, 2),
                "==" => (Tok::Eq, 2),
                "!=" => (Tok::Ne, 2),
                "<=" => (Tok::Le, 2),
                ">=" => (Tok::Ge, 2),
                "->" => (Tok::Arrow, 2),
                "&&" => (Tok::And, 2),
                "||" => (Tok::Or, 2),
                _ => (
                    match c {
                        '{' => Tok::LBrace,
                        '}' => Tok::RBrace,
                        '(' => Tok::LParen,
                        ')' => Tok::RParen,
                        '[' => Tok::LBracket,
                        ']' => Tok::RBracket,
                        ',' => Tok::Comma,
                        ';' => Tok::Semi,
                        ':' => Tok::Colon,
                        '.' => Tok::Dot,
                        '=' => Tok::Assign,
                        '<' => Tok::Lt,
                        '>' => Tok::Gt,
                        '+' => Tok::Plus,
                        '-' | '−' => Tok::Minus,
                        '*' | '·' => Tok::Star,
                        '/' => Tok::Slash,
                        '≤' => Tok::Le,
                        '≥' => Tok::Ge,
                        '≠' => Tok::Ne,
                        '→' => Tok::Arrow,
                        '∧' => Tok::And,
                        '∨' => Tok::Or,
                        '¬' | '!' => Tok::Not,
                        '∅' => Tok::Empty,
                        '|' => Tok::Bar,
                        '&' => Tok::Amp,
                        other => Tok::Unknown(other),
                    },
                    c.len_utf8(),
                ),
            };
            i += len;
            tok
        };
        out.push(Token {
            tok,
            span: Span::new(start, i),
            line_start,
        });
        line_start = false;
    }
    out.push(Token {
        tok: Tok::Eof,
        span: Span::new(src.len(), src.len()),
        line_start: true,
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<Tok> {
        lex(s).into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn numbers_ranges_and_paper_symbols() {
        assert_eq!(
            toks("yR..yM 2.5e1 ≤ ∧ ¬ // c"),
            vec![
                Tok::Ident("yR".into()),
                Tok::DotDot,
                Tok::Ident("yM".into()),
                Tok::Number(25.0),
                Tok::Le,
                Tok::And,
                Tok::Not,
                Tok::Eof
            ]
        );
        assert_eq!(
            toks("1..2"),
            vec![Tok::Number(1.0), Tok::DotDot, Tok::Number(2.0), Tok::Eof]
        );
    }

    #[test]
    fn line_start_marks_first_token_of_each_line() {
        let t = lex("a b\n  c");
        assert_eq!(
            t.iter().map(|t| t.line_start).collect::<Vec<_>>(),
            vec![true, false, true, true]
        );
    }

    #[test]
    fn strings_and_unterminated_strings() {
        assert_eq!(
            toks(r#""a \"b\"""#),
            vec![Tok::Str("a \"b\"".into()), Tok::Eof]
        );
        assert_eq!(
            toks("\"abc\nx"),
            vec![Tok::UnterminatedStr, Tok::Ident("x".into()), Tok::Eof]
        );
    }
}
