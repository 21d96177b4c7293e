//! Token-level mutations of the text formats (scene TOML, OBJ): numbers replaced with extreme
//! values, lines duplicated, deleted or inserted from a dictionary, values swapped between keys,
//! strings (TOML) or words (OBJ) replaced.

use crate::dict::{EXTREME, OBJ_LINES, OBJ_WORDS, SCENE_LINES, SCENE_STRINGS};
use crate::formats::Format;

#[derive(Clone, Debug)]
pub enum TextOp {
    /// The `nth` number becomes `EXTREME[value]`.
    Number {
        nth: u16,
        value: u8,
    },
    DupLine {
        nth: u16,
    },
    DelLine {
        nth: u16,
    },
    /// Swaps what follows the key (TOML: after `=`, OBJ: after the keyword) of two lines.
    SwapValues {
        a: u16,
        b: u16,
    },
    /// Inserts a dictionary line before line `nth`.
    InsertLine {
        nth: u16,
        line: u16,
    },
    /// The `nth` quoted string (TOML) or word (OBJ) becomes a dictionary entry.
    ReplaceString {
        nth: u16,
        with: u16,
    },
}

impl TextOp {
    pub fn apply(&self, format: Format, data: &mut Vec<u8>) {
        let text = String::from_utf8_lossy(data).into_owned();
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        let pick = |n: u16, len: usize| (len > 0).then(|| usize::from(n) % len);
        let (dict_lines, dict_strings) = match format {
            Format::Scene => (SCENE_LINES, SCENE_STRINGS),
            _ => (OBJ_LINES, OBJ_WORDS),
        };
        let out: String = match *self {
            TextOp::Number { nth, value } => {
                let spans = number_spans(&text);
                let Some(k) = pick(nth, spans.len()) else { return };
                let (s, e) = spans[k];
                format!("{}{}{}", &text[..s], EXTREME[usize::from(value) % EXTREME.len()], &text[e..])
            }
            TextOp::DupLine { nth } => {
                let Some(k) = pick(nth, lines.len()) else { return };
                let mut v = lines.clone();
                v.insert(k, lines[k]);
                v.concat()
            }
            TextOp::DelLine { nth } => {
                let Some(k) = pick(nth, lines.len()) else { return };
                let mut v = lines.clone();
                v.remove(k);
                v.concat()
            }
            TextOp::SwapValues { a, b } => {
                let sep = |l: &str| match format {
                    Format::Scene => l.find('=').map(|i| i + 1),
                    _ => l.trim_start().find(char::is_whitespace).map(|i| i + l.len() - l.trim_start().len()),
                };
                let keyed: Vec<(usize, usize)> =
                    lines.iter().enumerate().filter_map(|(i, l)| sep(l).map(|s| (i, s))).collect();
                let (Some(x), Some(y)) = (pick(a, keyed.len()), pick(b, keyed.len())) else { return };
                let ((ia, sa), (ib, sb)) = (keyed[x], keyed[y]);
                let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                let (va, vb) = (lines[ia][sa..].trim_end_matches('\n'), lines[ib][sb..].trim_end_matches('\n'));
                let end = |l: &str| if l.ends_with('\n') { "\n" } else { "" };
                v[ia] = format!("{}{}{}", &lines[ia][..sa], vb, end(lines[ia]));
                v[ib] = format!("{}{}{}", &lines[ib][..sb], va, end(lines[ib]));
                v.concat()
            }
            TextOp::InsertLine { nth, line } => {
                let k = pick(nth, lines.len() + 1).unwrap_or(0);
                let new = format!("{}\n", dict_lines[usize::from(line) % dict_lines.len()]);
                let mut v: Vec<&str> = lines.clone();
                if k == lines.len() && !text.is_empty() && !text.ends_with('\n') {
                    v.push("\n");
                }
                v.insert(k.min(v.len()), &new);
                v.concat()
            }
            TextOp::ReplaceString { nth, with } => {
                let spans = if format == Format::Scene { string_spans(&text) } else { word_spans(&text) };
                let Some(k) = pick(nth, spans.len()) else { return };
                let (s, e) = spans[k];
                format!("{}{}{}", &text[..s], dict_strings[usize::from(with) % dict_strings.len()], &text[e..])
            }
        };
        *data = out.into_bytes();
    }
}

/// Byte ranges of the numbers in `text` (not parts of names such as `rgba8unorm`).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let glued = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !starts || glued {
            i += 1;
            continue;
        }
        let s = i;
        i += 1;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.' || b[i] == b'_') {
            i += 1;
        }
        if i < b.len() && matches!(b[i], b'e' | b'E') {
            let mut j = i + 1;
            if j < b.len() && matches!(b[j], b'-' | b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
        }
        if i < b.len() && b[i].is_ascii_alphabetic() {
            continue;
        }
        spans.push((s, i));
    }
    spans
}

/// Byte ranges of the contents of double-quoted strings (without the quotes).
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut open = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i + 1),
            ('"', Some(s)) => {
                spans.push((s, i));
                open = None;
            }
            ('\n', Some(_)) => open = None,
            _ => {}
        }
    }
    spans
}

/// Byte ranges of the whitespace-separated words.
fn word_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, text.len()));
    }
    spans
}
