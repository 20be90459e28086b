//! `cargo xtask fn-lengths`: no function longer than its folder's limit, tests included: 80 lines
//! in the library crates, the root package and its tests, benchmarks and examples; 100 in
//! `xtask/` and `python/src/`. A function's length is its lines from the `fn` line to its
//! closing brace; braces inside strings, characters and comments do not count, and a `fn`
//! without a body (a trait's declaration) is no function.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// The folders checked (relative to the repository root) and their limits.
pub const LIMITS: [(&str, usize); 7] = [
    ("crates", 80),
    ("src", 80),
    ("tests", 80),
    ("benches", 80),
    ("examples", 80),
    ("xtask/src", 100),
    ("python/src", 100),
];

/// One function: where it starts (1-based line), its name and its length in lines.
#[derive(Debug, PartialEq)]
pub struct Function {
    /// The line of its `fn`.
    pub line: usize,
    /// Its name.
    pub name: String,
    /// Lines from the `fn` line to the closing brace, both included.
    pub lines: usize,
}

/// `text` with every comment, string and character literal blanked (newlines kept), so that
/// only the code's own braces and semicolons are left.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let next = c.get(i + 1).copied();
        let ident_before = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        let skip = if c[i] == '/' && next == Some('/') {
            c[i..]
                .iter()
                .position(|&x| x == '\n')
                .unwrap_or(c.len() - i)
        } else if c[i] == '/' && next == Some('*') {
            block_comment_len(&c[i..])
        } else if c[i] == '"' {
            string_len(&c[i..])
        } else if c[i] == 'r' && !ident_before && matches!(next, Some('#' | '"')) {
            raw_string_len(&c[i..]).unwrap_or(0)
        } else if c[i] == '\'' {
            char_len(&c[i..])
        } else {
            0
        };
        if skip == 0 {
            out.push(c[i]);
            i += 1;
        } else {
            for &ch in &c[i..i + skip] {
                blank(&mut out, ch);
            }
            i += skip;
        }
    }
    out
}

/// The length of the (nested) block comment `c` starts with.
fn block_comment_len(c: &[char]) -> usize {
    let (mut depth, mut i) = (0usize, 0);
    while i + 1 < c.len() {
        match (c[i], c[i + 1]) {
            ('/', '*') => (depth, i) = (depth + 1, i + 2),
            ('*', '/') => {
                depth -= 1;
                i += 2;
                if depth == 0 {
                    return i;
                }
            }
            _ => i += 1,
        }
    }
    c.len()
}

/// The length of the string literal `c` starts with (escapes honoured).
fn string_len(c: &[char]) -> usize {
    let mut i = 1;
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    c.len()
}

/// The length of the raw string `c` starts with (`r"..."`, `r#"..."#`), if it is one.
fn raw_string_len(c: &[char]) -> Option<usize> {
    let hashes = c[1..].iter().take_while(|&&x| x == '#').count();
    if c.get(1 + hashes) != Some(&'"') {
        return None;
    }
    let close: Vec<char> = std::iter::once('"')
        .chain(std::iter::repeat_n('#', hashes))
        .collect();
    let body = 2 + hashes;
    (body..=c.len().saturating_sub(close.len()))
        .find(|&k| c[k..k + close.len()] == close[..])
        .map(|k| k + close.len())
        .or(Some(c.len()))
}

/// The length of the character literal `c` starts with, or 0 for a lifetime (`'a`).
fn char_len(c: &[char]) -> usize {
    match (c.get(1), c.get(2)) {
        (Some('\\'), _) => c[2..].iter().position(|&x| x == '\'').map_or(0, |k| k + 3),
        (Some(_), Some('\'')) => 3,
        _ => 0,
    }
}

/// The name of the function a (code-only) line declares, if it does.
fn fn_name(line: &str) -> Option<&str> {
    let mut rest = line.trim_start();
    loop {
        let before = rest;
        for word in [
            "pub(crate)",
            "pub(super)",
            "pub",
            "const",
            "async",
            "unsafe",
        ] {
            if let Some(r) = rest.strip_prefix(word)
                && r.starts_with(char::is_whitespace)
            {
                rest = r.trim_start();
            }
        }
        if rest.starts_with("extern ") {
            rest = rest["extern ".len()..].trim_start();
            rest = rest.trim_start_matches(|ch: char| ch == '"' || ch.is_alphanumeric());
            rest = rest.trim_start();
        }
        if rest == before {
            break;
        }
    }
    let rest = rest.strip_prefix("fn")?;
    if !rest.starts_with(char::is_whitespace) {
        return None;
    }
    let rest = rest.trim_start();
    let end = rest
        .find(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
        .unwrap_or(rest.len());
    (end > 0).then(|| &rest[..end])
}

/// The braces, written as escapes so that a counter that does not read character literals
/// (`../shared/tools/fn_lengths.py`) sees this file's own functions balanced.
const OPEN: char = '\u{7b}';
const CLOSE: char = '\u{7d}';

/// Every function with a body in the Rust source `text`.
pub fn functions(text: &str) -> Vec<Function> {
    let code = code_only(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut found = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let Some(name) = fn_name(line) else {
            continue;
        };
        let mut depth = 0i64;
        let mut opened = false;
        'scan: for (j, l) in lines.iter().enumerate().skip(start) {
            // A signature line ending in `;` before any body: a declaration (`[T; 3]` inside
            // a signature does not end it).
            if !opened && l.trim_end().ends_with(';') && !l.contains(OPEN) {
                break;
            }
            for ch in l.chars() {
                match ch {
                    OPEN => (depth, opened) = (depth + 1, true),
                    CLOSE => depth -= 1,
                    _ => {}
                }
                if opened && depth == 0 {
                    found.push(Function {
                        line: start + 1,
                        name: name.to_string(),
                        lines: j - start + 1,
                    });
                    break 'scan;
                }
            }
        }
    }
    found
}

/// The `.rs` files under `dir`, outside any `target` folder, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                rust_files(&path, out)?;
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    Ok(())
}

/// `cargo xtask fn-lengths`: lists every function over its limit, and fails if there is one.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    anyhow::ensure!(args.is_empty(), "usage: cargo xtask fn-lengths");
    let root = crate::root();
    let mut over = Vec::new();
    let mut checked = 0;
    for (dir, limit) in LIMITS {
        let mut files = Vec::new();
        rust_files(&root.join(dir), &mut files)?;
        for file in files {
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            for f in functions(&text) {
                checked += 1;
                if f.lines > limit {
                    let rel = file
                        .strip_prefix(&root)
                        .unwrap_or(&file)
                        .display()
                        .to_string();
                    over.push((f.lines, limit, format!("{rel}:{}", f.line), f.name));
                }
            }
        }
    }
    over.sort_by_key(|o| std::cmp::Reverse(o.0));
    for (lines, limit, at, name) in &over {
        println!("{lines:5} lines (limit {limit}): {name} at {at}");
    }
    let limits =
        "80 lines in crates/, src/, tests/, benches/, examples/; 100 in xtask/src/ and python/src/";
    anyhow::ensure!(
        over.is_empty(),
        "{} of {checked} functions are over their limit ({limits}): split them",
        over.len()
    );
    println!("{checked} functions checked, none over its limit ({limits})");
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_count_code_braces_only() {
        let text = r####"
/// A doc comment with a brace {
pub(crate) fn a() -> char {
    let s = "}}}"; // }
    let r = r#"{"#;
    /* { nested /* } */ } */
    '{'
}

trait T {
    fn declared(&self);
    fn provided(&self) {}
}

fn lifetimes<'a>(x: &'a str) -> &'a str {
    x
}

fn arrays(
    x: [f64; 3],
) -> [f64; 3] {
    x
}
"####;
        let got: Vec<(String, usize, usize)> = functions(text)
            .into_iter()
            .map(|f| (f.name, f.line, f.lines))
            .collect();
        assert_eq!(
            got,
            vec![
                ("a".to_string(), 3, 6),
                ("provided".to_string(), 12, 1),
                ("lifetimes".to_string(), 15, 3),
                ("arrays".to_string(), 19, 5),
            ]
        );
    }

    #[test]
    fn names_after_qualifiers() {
        assert_eq!(fn_name("    pub const unsafe fn x_1() {"), Some("x_1"));
        assert_eq!(fn_name("extern \"C\" fn c() {"), Some("c"));
        assert_eq!(fn_name("let fnord = 1;"), None);
        assert_eq!(fn_name("fn(x) -> y"), None);
    }
}
