//! Located parse errors of the text inputs (HOA, MONA, LTLf).

/// A parse error at a 1-based line and character column of the parsed text.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct ParseError {
    /// Byte offset into the text.
    pub offset: usize,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

impl ParseError {
    /// An error at byte `offset` of `text`.
    pub fn at(text: &str, offset: usize, message: impl Into<String>) -> ParseError {
        let offset = offset.min(text.len());
        let before = text.get(..offset).unwrap_or(text);
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before.get(start..).map_or(1, |s| s.chars().count() + 1);
        ParseError {
            offset,
            line,
            column,
            message: message.into(),
        }
    }
}

/// A short, sanitized rendering of a token of an input file, for messages: at most 12
/// characters, letters, digits and `_ . - @ " ! & | ( ) [ ]` kept, anything else shown as
/// `?`, `…` when cut. Messages never echo more of a file than this: the file may be anything a
/// case names (`/etc/shadow`), and the output may be seen by the case's author.
pub fn token(s: &str) -> String {
    const MAX: usize = 12;
    let mut out: String = s
        .chars()
        .take(MAX)
        .map(|c| {
            if c.is_alphanumeric() || "_.-@\"!&|()[]".contains(c) {
                c
            } else {
                '?'
            }
        })
        .collect();
    if s.chars().count() > MAX {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_short_and_printable() {
        assert_eq!(token("abc"), "abc");
        assert_eq!(token("a\u{0}b\n"), "a?b?");
        assert_eq!(token("root:$y$j9T$abc"), "root??y?j9T?…");
        let long = "x".repeat(100);
        assert_eq!(token(&long).chars().count(), 13);
    }

    #[test]
    fn line_and_column() {
        let e = ParseError::at("ab\ncdé f", 7, "x");
        assert_eq!((e.line, e.column), (2, 4));
        assert_eq!(e.to_string(), "2:4: x");
        let e = ParseError::at("abc", 0, "y");
        assert_eq!((e.line, e.column), (1, 1));
    }
}
