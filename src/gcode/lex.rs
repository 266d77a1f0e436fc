//! Lexical rules (LinuxCNC's RS274/NGC): physical lines, comments, words `letter number`.
//!
//! - Lines end at LF, CRLF or CR; line numbers are 1-based physical lines, columns 1-based
//!   characters.
//! - Letters are case-insensitive outside comments; spaces and tabs outside comments are
//!   ignored everywhere, also between a letter and its number and inside the number (`X 3`,
//!   `X1 .5` = `X1.5`, as LinuxCNC strips them before parsing).
//! - Comments: `(` to the next `)` on the line (a `(` inside: nested comment, no `)`: unclosed
//!   comment), `;` to the end of the line.
//! - A number: an optional sign, digits with at most one point, at least one digit, parsed as
//!   `f64` from the text. No exponent (`X1e2` is `X1` followed by a word `E2`).
//! - Non-ASCII outside comments, or a line over [`MAX_LINE_BYTES`] bytes: an error.

use super::GcodeError;

/// The keywords of LinuxCNC's O-word flow control.
const FLOW: &[&str] = &[
    "sub",
    "endsub",
    "call",
    "return",
    "do",
    "while",
    "endwhile",
    "if",
    "elseif",
    "else",
    "endif",
    "repeat",
    "endrepeat",
    "break",
    "continue",
];

/// Longest accepted physical line (bytes).
pub const MAX_LINE_BYTES: usize = 4096;

/// One word: an upper-case letter and its number, at a 1-based column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Word {
    /// `b'A'..=b'Z'`.
    pub letter: u8,
    /// The number, parsed from the text.
    pub value: f64,
    /// Column of the letter.
    pub column: usize,
}

/// What a line holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// Nothing but spaces and comments.
    Blank,
    /// A `%` alone (with spaces and comments), at this column.
    Percent(usize),
    /// Words (in [`Lexer::words`]).
    Words,
}

/// The physical lines of a text: `(line number, text without its end)`.
pub fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let bytes = text.as_bytes();
    let mut pos = 0;
    let mut n = 0;
    core::iter::from_fn(move || {
        if pos >= bytes.len() {
            return None;
        }
        let start = pos;
        let mut end = pos;
        while end < bytes.len() && bytes[end] != b'\n' && bytes[end] != b'\r' {
            end += 1;
        }
        pos = end;
        if pos < bytes.len() {
            pos += if bytes[pos] == b'\r' && bytes.get(pos + 1) == Some(&b'\n') { 2 } else { 1 };
        }
        n += 1;
        // `end` is at an ASCII byte or the end: a char boundary.
        Some((n, &text[start..end]))
    })
}

/// A reusable lexer of one line at a time.
#[derive(Debug, Default)]
pub struct Lexer {
    /// The words of the last line lexed, in order.
    pub words: Vec<Word>,
    number: String,
}

fn err(line: usize, column: usize, message: impl Into<String>) -> GcodeError {
    GcodeError { line, column, message: message.into(), too_large: false }
}

impl Lexer {
    /// Lexes line `line` (its text without the line end) into [`Self::words`].
    pub fn lex(&mut self, line: usize, text: &str) -> Result<LineKind, GcodeError> {
        self.words.clear();
        if text.len() > MAX_LINE_BYTES {
            return Err(err(
                line,
                1,
                format!("the line is {} bytes long, over the limit of {MAX_LINE_BYTES}", text.len()),
            ));
        }
        let mut percent = None;
        let mut chars = text.chars().enumerate().map(|(i, c)| (i + 1, c)).peekable();
        while let Some((col, c)) = chars.next() {
            match c {
                ' ' | '\t' => {}
                '(' => {
                    let mut closed = false;
                    for (ic, inner) in chars.by_ref() {
                        match inner {
                            ')' => {
                                closed = true;
                                break;
                            }
                            '(' => return Err(err(line, ic, "nested comment: '(' inside a ( ) comment")),
                            _ => {}
                        }
                    }
                    if !closed {
                        return Err(err(line, col, "unclosed comment: '(' without ')' on the line"));
                    }
                }
                ';' => break,
                '%' => {
                    if percent.is_some() || !self.words.is_empty() {
                        return Err(err(line, col, "'%' must be alone on its line"));
                    }
                    percent = Some(col);
                }
                'a'..='z' | 'A'..='Z' => {
                    if let Some(p) = percent {
                        return Err(err(line, p, "'%' must be alone on its line"));
                    }
                    let letter = c.to_ascii_uppercase() as u8;
                    let value = self.number(line, col, letter, &mut chars)?;
                    self.words.push(Word { letter, value, column: col });
                    if letter == b'O' {
                        // O-word flow (`O100 sub`, `O100 if [...]`): a name after the number.
                        while chars.peek().is_some_and(|&(_, c)| c == ' ' || c == '\t') {
                            chars.next();
                        }
                        let name: String = chars
                            .clone()
                            .map(|(_, c)| c)
                            .take_while(char::is_ascii_alphabetic)
                            .collect::<String>()
                            .to_ascii_lowercase();
                        if FLOW.contains(&name.as_str()) {
                            let o = self.words.last().map_or(0.0, |w| w.value);
                            return Err(err(
                                line,
                                col,
                                format!(
                                    "O-word flow control (O{o} {name}) is not supported: post the program without subroutines and loops"
                                ),
                            ));
                        }
                    }
                }
                '#' => return Err(err(line, col, "parameters (#) are not supported")),
                '[' => return Err(err(line, col, "expressions ([...]) are not supported")),
                '/' => return Err(err(line, col, "block delete (/) is not supported")),
                '@' | '^' => {
                    return Err(err(line, col, format!("polar coordinates ({c}) are not supported")));
                }
                '0'..='9' | '.' | '+' | '-' => {
                    return Err(err(line, col, format!("a number without a letter ('{c}')")));
                }
                c if !c.is_ascii() => {
                    return Err(err(line, col, format!("non-ASCII character {c:?} outside a comment")));
                }
                c => return Err(err(line, col, format!("unexpected character {c:?}"))),
            }
        }
        Ok(match percent {
            Some(col) => LineKind::Percent(col),
            None if self.words.is_empty() => LineKind::Blank,
            None => LineKind::Words,
        })
    }

    /// The number after the letter at `col`.
    fn number(
        &mut self,
        line: usize,
        col: usize,
        letter: u8,
        chars: &mut core::iter::Peekable<impl Iterator<Item = (usize, char)> + Clone>,
    ) -> Result<f64, GcodeError> {
        let l = letter as char;
        self.number.clear();
        let mut digits = 0;
        let mut point = false;
        let mut first = true;
        while let Some(&(ic, c)) = chars.peek() {
            match c {
                ' ' | '\t' => {}
                '+' | '-' if first => self.number.push(c),
                '0'..='9' => {
                    digits += 1;
                    self.number.push(c);
                }
                '.' if point => {
                    return Err(err(line, ic, format!("the number of the {l} word has two decimal points")));
                }
                '.' => {
                    point = true;
                    self.number.push(c);
                }
                _ => break,
            }
            if c != ' ' && c != '\t' {
                first = false;
            }
            chars.next();
        }
        if digits == 0 {
            let (ic, next) = chars.peek().copied().unwrap_or((col + 1, ' '));
            return Err(match next {
                '[' => err(line, ic, "expressions ([...]) are not supported"),
                '#' => err(line, ic, "parameters (#) are not supported"),
                '<' if letter == b'O' => err(
                    line,
                    col,
                    "O-word flow control (named O-words) is not supported: post the program without subroutines and loops",
                ),
                c if c.is_ascii_alphabetic() => err(
                    line,
                    col,
                    format!("the {l} word has no number (functions and named words are not supported)"),
                ),
                _ => err(line, col, format!("the {l} word has no number")),
            });
        }
        match self.number.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(err(line, col, format!("the number of the {l} word is out of range"))),
        }
    }
}
