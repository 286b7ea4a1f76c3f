//! registered in lib.rs as pub mod pyliteral
//!
//! A parser for the Python-literal subset that `.layout` files are written in.
//!
//! The reference reads layouts with Python's `eval`, so a layout is a Python expression, not JSON: it may use
//! single quotes, triple-quoted strings, `True`/`False`/`None`, tuples, `float('inf')`, trailing commas and
//! `#` comments. This module accepts exactly those literal forms (no names, operators or calls other than
//! unary signs and `float(...)`) and keeps the source location of every value, so callers can report
//! `line:col` for a bad field, and even for a single character inside a string (the grid).
//!
//! The parser never panics: nesting depth is bounded and every malformed input becomes a [`PyError`].

use std::fmt;

/// A 1-based source location.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Loc {
    /// Line, counting from 1.
    pub line: u32,
    /// Column in characters, counting from 1.
    pub col: u32,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// A Python literal value; children carry their own locations.
#[derive(Clone, Debug, PartialEq)]
pub enum PyValue {
    /// `None`
    None,
    /// `True` / `False`
    Bool(bool),
    /// An integer that fits in `i64`.
    Int(i64),
    /// A float, including `float('inf')` and `float('nan')`.
    Float(f64),
    /// A string (adjacent literals already concatenated).
    Str(String),
    /// `[...]`
    List(Vec<Spanned>),
    /// `(...)` with at least one comma, or `()`.
    Tuple(Vec<Spanned>),
    /// `{k: v, ...}` in source order; repeated keys are kept (see [`Spanned::get`]).
    Dict(Vec<(Spanned, Spanned)>),
}

/// A value with the location where it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned {
    /// The value.
    pub value: PyValue,
    /// Where its first character is.
    pub loc: Loc,
    /// For strings: the source location of every decoded character (empty for other values).
    pub chars: Vec<Loc>,
}

impl Spanned {
    /// For a dict, the value of the string key `key`; like Python, the last occurrence wins.
    pub fn get(&self, key: &str) -> Option<&Spanned> {
        match &self.value {
            PyValue::Dict(pairs) => pairs
                .iter()
                .rev()
                .find(|(k, _)| matches!(&k.value, PyValue::Str(s) if s == key))
                .map(|(_, v)| v),
            _ => None,
        }
    }

    /// The location of decoded character `i` of a string, or the value's own location.
    pub fn char_loc(&self, i: usize) -> Loc {
        self.chars.get(i).copied().unwrap_or(self.loc)
    }

    /// Converts to JSON (tuples become arrays); fails on non-finite floats and non-string dict keys.
    pub fn to_json(&self) -> Result<serde_json::Value, PyError> {
        use serde_json::Value;
        Ok(match &self.value {
            PyValue::None => Value::Null,
            PyValue::Bool(b) => Value::Bool(*b),
            PyValue::Int(i) => Value::from(*i),
            PyValue::Float(x) => match serde_json::Number::from_f64(*x) {
                Some(n) => Value::Number(n),
                None => {
                    return Err(PyError::new(
                        self.loc,
                        format!("{x} cannot be stored in JSON"),
                    ))
                }
            },
            PyValue::Str(s) => Value::String(s.clone()),
            PyValue::List(items) | PyValue::Tuple(items) => Value::Array(
                items
                    .iter()
                    .map(Spanned::to_json)
                    .collect::<Result<_, _>>()?,
            ),
            PyValue::Dict(pairs) => {
                let mut map = serde_json::Map::new();
                for (k, v) in pairs {
                    let PyValue::Str(key) = &k.value else {
                        return Err(PyError::new(
                            k.loc,
                            format!("expected a string key, found {}", k.value.kind()),
                        ));
                    };
                    // Python keeps a repeated key at its first position with the last value; so does
                    // serde_json's insertion-ordered map.
                    map.insert(key.clone(), v.to_json()?);
                }
                Value::Object(map)
            }
        })
    }
}

impl PyValue {
    /// A short name of the value's type for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            PyValue::None => "None",
            PyValue::Bool(_) => "a bool",
            PyValue::Int(_) => "an int",
            PyValue::Float(_) => "a float",
            PyValue::Str(_) => "a string",
            PyValue::List(_) => "a list",
            PyValue::Tuple(_) => "a tuple",
            PyValue::Dict(_) => "a dict",
        }
    }
}

/// A syntax error with its location.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{loc}: {message}")]
pub struct PyError {
    /// Where the problem is.
    pub loc: Loc,
    /// What was expected and what was found.
    pub message: String,
}

impl PyError {
    /// Builds an error.
    pub fn new(loc: Loc, message: impl Into<String>) -> PyError {
        PyError {
            loc,
            message: message.into(),
        }
    }
}

/// Deepest nesting accepted; keeps recursion bounded on hostile input.
const MAX_DEPTH: usize = 128;

/// Parses one Python literal expression (surrounding whitespace and comments allowed).
///
/// Line ends are read as Python reads a text file (`\r\n` and a lone `\r` become `\n`), and a leading
/// byte-order mark is skipped.
pub fn parse(text: &str) -> Result<Spanned, PyError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut chars: Vec<char> = Vec::with_capacity(text.len());
    let mut it = text.chars().peekable();
    while let Some(c) = it.next() {
        if c == '\r' {
            it.next_if_eq(&'\n');
            chars.push('\n');
        } else {
            chars.push(c);
        }
    }
    let mut p = Parser {
        chars,
        i: 0,
        line: 1,
        col: 1,
    };
    p.skip_trivia()?;
    let v = p.value(0)?;
    p.skip_trivia()?;
    if p.i < p.chars.len() {
        return Err(p.err_here(format!(
            "expected end of input, found {}",
            p.describe_here()
        )));
    }
    Ok(v)
}

struct Parser {
    chars: Vec<char>,
    i: usize,
    line: u32,
    col: u32,
}

impl Parser {
    fn loc(&self) -> Loc {
        Loc {
            line: self.line,
            col: self.col,
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn peek_at(&self, k: usize) -> Option<char> {
        self.chars.get(self.i + k).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.i += 1;
        if c == '\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }

    fn err_here(&self, message: String) -> PyError {
        PyError::new(self.loc(), message)
    }

    fn describe_here(&self) -> String {
        match self.peek() {
            None => "end of input".to_string(),
            Some('\n') => "end of line".to_string(),
            Some(c) => format!("{c:?}"),
        }
    }

    /// Skips whitespace, comments and backslash line continuations.
    fn skip_trivia(&mut self) -> Result<(), PyError> {
        while let Some(c) = self.peek() {
            match c {
                ' ' | '\t' | '\n' | '\r' | '\x0c' => {
                    self.bump();
                }
                '#' => {
                    while let Some(c) = self.peek() {
                        if c == '\n' {
                            break;
                        }
                        self.bump();
                    }
                }
                '\\' => {
                    let at = self.loc();
                    self.bump();
                    if self.peek() == Some('\r') {
                        self.bump();
                    }
                    if self.bump() != Some('\n') {
                        return Err(PyError::new(at, "unexpected '\\' outside a string"));
                    }
                }
                _ => break,
            }
        }
        Ok(())
    }

    fn spanned(value: PyValue, loc: Loc) -> Spanned {
        Spanned {
            value,
            loc,
            chars: Vec::new(),
        }
    }

    fn value(&mut self, depth: usize) -> Result<Spanned, PyError> {
        if depth > MAX_DEPTH {
            return Err(self.err_here(format!("nesting deeper than {MAX_DEPTH} levels")));
        }
        let loc = self.loc();
        match self.peek() {
            None => Err(self.err_here("expected a value, found end of input".to_string())),
            Some('{') => self.dict(depth),
            Some('[') => {
                self.bump();
                let (items, _) = self.sequence(']', depth)?;
                Ok(Self::spanned(PyValue::List(items), loc))
            }
            Some('(') => {
                self.bump();
                let (mut items, comma) = self.sequence(')', depth)?;
                if items.len() == 1 && !comma {
                    // `(x)` is just x in parentheses; report x at the parenthesis.
                    let mut v = items.pop().expect("one item");
                    v.loc = loc;
                    Ok(v)
                } else {
                    Ok(Self::spanned(PyValue::Tuple(items), loc))
                }
            }
            Some('-') | Some('+') => {
                let neg = self.bump() == Some('-');
                self.skip_trivia()?;
                let starts_number = self.peek().is_some_and(|c| c.is_ascii_digit())
                    || (self.peek() == Some('.')
                        && self.peek_at(1).is_some_and(|d| d.is_ascii_digit()));
                if starts_number {
                    let mut v = self.number(neg, loc)?;
                    v.loc = loc;
                    return Ok(v);
                }
                let inner = self.value(depth + 1)?;
                let value = match inner.value {
                    PyValue::Int(i) if neg => match i.checked_neg() {
                        Some(n) => PyValue::Int(n),
                        None => return Err(PyError::new(loc, "integer too large")),
                    },
                    PyValue::Float(x) if neg => PyValue::Float(-x),
                    PyValue::Bool(b) => PyValue::Int(if neg { -(b as i64) } else { b as i64 }),
                    v @ (PyValue::Int(_) | PyValue::Float(_)) => v,
                    other => {
                        return Err(PyError::new(
                            inner.loc,
                            format!("expected a number after the sign, found {}", other.kind()),
                        ))
                    }
                };
                Ok(Self::spanned(value, loc))
            }
            Some(c)
                if c.is_ascii_digit()
                    || (c == '.' && self.peek_at(1).is_some_and(|d| d.is_ascii_digit())) =>
            {
                self.number(false, loc)
            }
            Some(c) if c == '"' || c == '\'' => self.strings(),
            Some(c) if c.is_alphabetic() || c == '_' => {
                // A string prefix (r, u, R, U) directly followed by a quote.
                if matches!(c, 'r' | 'R' | 'u' | 'U') && matches!(self.peek_at(1), Some('"' | '\''))
                {
                    return self.strings();
                }
                self.name(depth)
            }
            Some(_) => {
                Err(self.err_here(format!("expected a value, found {}", self.describe_here())))
            }
        }
    }

    /// Parses items up to `close`; returns them and whether any comma was seen.
    fn sequence(&mut self, close: char, depth: usize) -> Result<(Vec<Spanned>, bool), PyError> {
        let mut items = Vec::new();
        let mut comma = false;
        loop {
            self.skip_trivia()?;
            if self.peek() == Some(close) {
                self.bump();
                return Ok((items, comma));
            }
            items.push(self.value(depth + 1)?);
            self.skip_trivia()?;
            match self.peek() {
                Some(',') => {
                    self.bump();
                    comma = true;
                }
                Some(c) if c == close => {}
                _ => {
                    return Err(self.err_here(format!(
                        "expected ',' or '{close}', found {}",
                        self.describe_here()
                    )));
                }
            }
        }
    }

    fn dict(&mut self, depth: usize) -> Result<Spanned, PyError> {
        let loc = self.loc();
        self.bump();
        let mut pairs = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.peek() == Some('}') {
                self.bump();
                return Ok(Self::spanned(PyValue::Dict(pairs), loc));
            }
            let key = self.value(depth + 1)?;
            if matches!(key.value, PyValue::List(_) | PyValue::Dict(_)) {
                return Err(PyError::new(
                    key.loc,
                    format!("{} cannot be a dict key", key.value.kind()),
                ));
            }
            self.skip_trivia()?;
            if self.peek() != Some(':') {
                return Err(self.err_here(format!(
                    "expected ':' after a dict key, found {}",
                    self.describe_here()
                )));
            }
            self.bump();
            self.skip_trivia()?;
            let value = self.value(depth + 1)?;
            pairs.push((key, value));
            self.skip_trivia()?;
            match self.peek() {
                Some(',') => {
                    self.bump();
                }
                Some('}') => {}
                _ => {
                    return Err(self.err_here(format!(
                        "expected ',' or '}}', found {}",
                        self.describe_here()
                    )))
                }
            }
        }
    }

    fn name(&mut self, depth: usize) -> Result<Spanned, PyError> {
        let loc = self.loc();
        let mut word = String::new();
        while let Some(c) = self.peek() {
            if c.is_alphanumeric() || c == '_' {
                word.push(c);
                self.bump();
            } else {
                break;
            }
        }
        let value = match word.as_str() {
            "None" => PyValue::None,
            "True" => PyValue::Bool(true),
            "False" => PyValue::Bool(false),
            "float" => return self.float_call(loc, depth),
            "inf" | "nan" | "infinity" => {
                return Err(PyError::new(
                    loc,
                    format!("unknown name '{word}' (write float('{word}'))"),
                ))
            }
            _ => {
                return Err(PyError::new(
                    loc,
                    format!("unknown name '{word}' (expected True, False, None or float(...))"),
                ))
            }
        };
        Ok(Self::spanned(value, loc))
    }

    /// `float(x)` where x is a string such as 'inf', '-inf', 'nan', '1.5', or a number.
    fn float_call(&mut self, loc: Loc, depth: usize) -> Result<Spanned, PyError> {
        self.skip_trivia()?;
        if self.peek() != Some('(') {
            return Err(self.err_here(format!(
                "expected '(' after float, found {}",
                self.describe_here()
            )));
        }
        self.bump();
        self.skip_trivia()?;
        let arg = self.value(depth + 1)?;
        self.skip_trivia()?;
        if self.peek() == Some(',') {
            self.bump();
            self.skip_trivia()?;
        }
        if self.peek() != Some(')') {
            return Err(self.err_here(format!(
                "expected ')' to close float(, found {}",
                self.describe_here()
            )));
        }
        self.bump();
        let x = match &arg.value {
            PyValue::Int(i) => *i as f64,
            PyValue::Float(x) => *x,
            PyValue::Bool(b) => *b as u8 as f64,
            PyValue::Str(s) => parse_float_text(s)
                .ok_or_else(|| PyError::new(arg.loc, format!("float() cannot read {s:?}")))?,
            other => {
                return Err(PyError::new(
                    arg.loc,
                    format!("float() cannot take {}", other.kind()),
                ))
            }
        };
        Ok(Self::spanned(PyValue::Float(x), loc))
    }

    /// A decimal int or float; `neg` when a minus sign (at `loc`) came first, so that i64::MIN reads.
    fn number(&mut self, neg: bool, loc: Loc) -> Result<Spanned, PyError> {
        let mut text = String::new();
        let mut is_float = false;
        let digits = |p: &mut Parser, text: &mut String| {
            while let Some(c) = p.peek() {
                if c.is_ascii_digit() {
                    text.push(c);
                    p.bump();
                } else if c == '_'
                    && p.peek_at(1).is_some_and(|d| d.is_ascii_digit())
                    && !text.is_empty()
                {
                    p.bump();
                } else {
                    break;
                }
            }
        };
        digits(self, &mut text);
        if self.peek() == Some('.') {
            is_float = true;
            text.push('.');
            self.bump();
            digits(self, &mut text);
        }
        if matches!(self.peek(), Some('e' | 'E')) {
            let sign = self.peek_at(1);
            let has_digit = |c: Option<char>| c.is_some_and(|d| d.is_ascii_digit());
            if has_digit(sign) || (matches!(sign, Some('+' | '-')) && has_digit(self.peek_at(2))) {
                is_float = true;
                text.push('e');
                self.bump();
                if let Some(s @ ('+' | '-')) = self.peek() {
                    text.push(s);
                    self.bump();
                }
                digits(self, &mut text);
            }
        }
        if let Some(c) = self.peek() {
            if c.is_alphanumeric() || c == '_' || c == '.' {
                return Err(self.err_here(format!("unexpected {c:?} in a number")));
            }
        }
        let leading_zero =
            text.len() > 1 && text.starts_with('0') && text.chars().any(|c| c != '0');
        if neg {
            text.insert(0, '-');
        }
        let value = if is_float {
            match text.parse::<f64>() {
                Ok(x) => PyValue::Float(x),
                Err(_) => {
                    return Err(PyError::new(
                        loc,
                        format!("cannot read {text:?} as a number"),
                    ))
                }
            }
        } else {
            if leading_zero {
                return Err(PyError::new(
                    loc,
                    "leading zeros are not allowed in an integer",
                ));
            }
            match text.parse::<i64>() {
                Ok(i) => PyValue::Int(i),
                Err(_) => return Err(PyError::new(loc, format!("integer {text} is too large"))),
            }
        };
        Ok(Self::spanned(value, loc))
    }

    /// One or more adjacent string literals, concatenated as Python does.
    fn strings(&mut self) -> Result<Spanned, PyError> {
        let loc = self.loc();
        let mut text = String::new();
        let mut chars = Vec::new();
        loop {
            self.string_literal(&mut text, &mut chars)?;
            // Look past trivia for another literal without consuming anything else.
            let save = (self.i, self.line, self.col);
            self.skip_trivia()?;
            let next_is_str = match self.peek() {
                Some('"' | '\'') => true,
                Some('r' | 'R' | 'u' | 'U') => matches!(self.peek_at(1), Some('"' | '\'')),
                _ => false,
            };
            if !next_is_str {
                (self.i, self.line, self.col) = save;
                break;
            }
        }
        Ok(Spanned {
            value: PyValue::Str(text),
            loc,
            chars,
        })
    }

    fn string_literal(&mut self, text: &mut String, chars: &mut Vec<Loc>) -> Result<(), PyError> {
        let start = self.loc();
        let mut raw = false;
        if let Some(c @ ('r' | 'R' | 'u' | 'U')) = self.peek() {
            raw = matches!(c, 'r' | 'R');
            self.bump();
        }
        let quote = self.bump().expect("caller checked for a quote");
        let triple = self.peek() == Some(quote) && self.peek_at(1) == Some(quote);
        if triple {
            self.bump();
            self.bump();
        }
        loop {
            let here = self.loc();
            let Some(c) = self.peek() else {
                return Err(PyError::new(
                    start,
                    "unterminated string (no closing quote)",
                ));
            };
            if c == quote {
                if !triple {
                    self.bump();
                    return Ok(());
                }
                if self.peek_at(1) == Some(quote) && self.peek_at(2) == Some(quote) {
                    self.bump();
                    self.bump();
                    self.bump();
                    return Ok(());
                }
            }
            if c == '\n' && !triple {
                return Err(PyError::new(
                    here,
                    "unterminated string (line ended before the closing quote)",
                ));
            }
            self.bump();
            if c != '\\' {
                text.push(c);
                chars.push(here);
                continue;
            }
            let Some(e) = self.peek() else {
                return Err(PyError::new(
                    start,
                    "unterminated string (no closing quote)",
                ));
            };
            if raw {
                // In a raw string a backslash stays, and it still keeps the next quote from closing.
                text.push('\\');
                chars.push(here);
                text.push(e);
                chars.push(self.loc());
                self.bump();
                continue;
            }
            self.bump();
            let decoded = match e {
                '\n' => continue,
                '\\' => '\\',
                '\'' => '\'',
                '"' => '"',
                'n' => '\n',
                't' => '\t',
                'r' => '\r',
                'a' => '\x07',
                'b' => '\x08',
                'f' => '\x0c',
                'v' => '\x0b',
                '0'..='7' => {
                    let mut n = e.to_digit(8).unwrap_or(0);
                    for _ in 0..2 {
                        match self.peek().and_then(|d| d.to_digit(8)) {
                            Some(d) => {
                                n = n * 8 + d;
                                self.bump();
                            }
                            None => break,
                        }
                    }
                    char::from_u32(n).ok_or_else(|| PyError::new(here, "bad octal escape"))?
                }
                'x' => self.hex_escape(2, here)?,
                'u' => self.hex_escape(4, here)?,
                'U' => self.hex_escape(8, here)?,
                'N' => return Err(PyError::new(here, "\\N{...} escapes are not supported")),
                other => {
                    // Python keeps unknown escapes as written.
                    text.push('\\');
                    chars.push(here);
                    other
                }
            };
            text.push(decoded);
            chars.push(here);
        }
    }

    fn hex_escape(&mut self, n: usize, at: Loc) -> Result<char, PyError> {
        let mut v: u32 = 0;
        for _ in 0..n {
            match self.peek().and_then(|d| d.to_digit(16)) {
                Some(d) => {
                    v = v * 16 + d;
                    self.bump();
                }
                None => {
                    return Err(PyError::new(
                        at,
                        format!("expected {n} hex digits in the escape"),
                    ))
                }
            }
        }
        char::from_u32(v)
            .ok_or_else(|| PyError::new(at, format!("escape \\{v:x} is not a valid character")))
    }
}

/// Reads the argument of `float("...")` the way Python does: surrounding whitespace, a sign, digits or
/// inf/infinity/nan in any case.
fn parse_float_text(s: &str) -> Option<f64> {
    let t = s.trim();
    let (neg, body) = match t.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, t.strip_prefix('+').unwrap_or(t)),
    };
    let lower = body.to_ascii_lowercase();
    let x = match lower.as_str() {
        "inf" | "infinity" => f64::INFINITY,
        "nan" => f64::NAN,
        _ => {
            let ok = !body.is_empty()
                && body
                    .chars()
                    .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-' | '_'))
                && body.chars().any(|c| c.is_ascii_digit());
            if !ok {
                return None;
            }
            body.replace('_', "").parse::<f64>().ok()?
        }
    };
    Some(if neg { -x } else { x })
}
