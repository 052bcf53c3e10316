//! The module layering of `docs/architecture.md` holds in the source.
//!
//! `docs/architecture.md` carries a layer table between `<!-- layers: begin -->` and
//! `<!-- layers: end -->`; each row is `| layer | `module` | holds | may import |`. This test
//! reads that table and every `src/**/*.rs`, and checks each `crate::…` path the code names
//! (`use`, `pub use`, grouped `use crate::{a::b, c::{d, e}}` over any number of lines, and paths
//! inline in expressions and types) against the row of the file's owning module: the first path
//! component under `src/`. `super::…` paths are resolved against the file's module (and any
//! inline `mod name { … }` around them); those that climb out of the owning module are checked
//! like `crate::…` paths. Comments (line, doc and nested block comments), string, raw-string
//! and char literals, and `$crate` in macros are not code and are skipped.
//!
//! A path into another top-level module passes when the owner's row allows `*`, or one of its
//! *may import* entries is a prefix of the path at segment boundaries (`track::beam::element`
//! allows `crate::track::beam::element::X`, not `crate::track::plane`). It fails as well when
//! a file's owning module has no row, when a row names a module with nothing under `src/`, or
//! when a *may import* entry names no module under `src/`. The crate root and the binary
//! ([`EXEMPT`]) stand above every layer and are not checked.
//!
//! Imports through a name brought in by an earlier `use` (`use crate::track; … track::plane::X`)
//! are not followed; the `use` itself is checked, and a module import is only allowed when the
//! whole module is, so the check stays conservative.
//!
//! The checker, [`check_layering`], is a pure function of the document text and the
//! `(path, text)` of the source files; the unit tests below run it on small in-memory inputs,
//! and [`layering_follows_the_architecture_table`] runs it on the repository.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::fs;
use std::path::Path;

/// The document holding the layer table, relative to the crate root.
const DOC: &str = "docs/architecture.md";
const BEGIN: &str = "<!-- layers: begin -->";
const END: &str = "<!-- layers: end -->";
/// The crate root and the binary: above every layer, not checked.
const EXEMPT: [&str; 4] = [
    "src/lib.rs",
    "src/main.rs",
    "src/launch.rs",
    "src/cli/mod.rs",
];

// ---------------------------------------------------------------------------------------------
// The layer table
// ---------------------------------------------------------------------------------------------

/// What one row's *may import* cell allows outside the module itself.
#[derive(Debug, Clone, PartialEq)]
enum Allowed {
    /// `*`: every module.
    Anything,
    /// `—` (empty list) or a list of module paths, each allowing itself and what is under it.
    Paths(Vec<Vec<String>>),
}

#[derive(Debug, Clone)]
struct Row {
    module: String,
    allowed: Allowed,
    /// 1-based line of the row in the document.
    line: usize,
}

impl Row {
    /// `coupling may import config, platform` / `platform may import nothing outside itself`.
    fn rule(&self) -> String {
        match &self.allowed {
            Allowed::Anything => format!("{} may import anything", self.module),
            Allowed::Paths(p) if p.is_empty() => {
                format!("{} may import nothing outside itself", self.module)
            }
            Allowed::Paths(p) => {
                let list: Vec<String> = p.iter().map(|s| s.join("::")).collect();
                format!("{} may import {}", self.module, list.join(", "))
            }
        }
    }

    fn allows(&self, path: &[String]) -> bool {
        match &self.allowed {
            Allowed::Anything => true,
            Allowed::Paths(entries) => entries
                .iter()
                .any(|e| path.len() >= e.len() && path[..e.len()] == e[..]),
        }
    }
}

fn is_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_alphabetic() || c == '_')
        && chars.all(|c| c.is_alphanumeric() || c == '_')
        && s != "_"
}

/// `` `a::b` `` → `["a", "b"]`.
fn backticked_path(cell: &str) -> Option<Vec<String>> {
    let inner = cell.strip_prefix('`')?.strip_suffix('`')?;
    let segs: Vec<String> = inner.split("::").map(str::to_string).collect();
    segs.iter().all(|s| is_ident(s)).then_some(segs)
}

fn cells(line: &str) -> Option<Vec<String>> {
    let inner = line.trim().strip_prefix('|')?.strip_suffix('|')?;
    Some(inner.split('|').map(|c| c.trim().to_string()).collect())
}

fn parse_allowed(cell: &str) -> Result<Allowed, String> {
    match cell {
        "*" | "`*`" => return Ok(Allowed::Anything),
        "—" => return Ok(Allowed::Paths(Vec::new())),
        "" => return Err("the *may import* cell is empty (write `—` for nothing)".into()),
        _ => {}
    }
    cell.split(',')
        .map(|entry| {
            backticked_path(entry.trim()).ok_or_else(|| {
                format!(
                    "*may import* entry {:?} is not a backticked module path like `track::beam`",
                    entry.trim()
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Allowed::Paths)
}

/// The rows of the layer table in `doc`, by module.
fn parse_table(doc: &str) -> Result<BTreeMap<String, Row>, String> {
    let lines: Vec<&str> = doc.lines().collect();
    let find = |marker: &str| -> Result<usize, String> {
        let hits: Vec<usize> = (0..lines.len())
            .filter(|&i| lines[i].trim() == marker)
            .collect();
        match hits[..] {
            [i] => Ok(i),
            [] => Err(format!("no `{marker}` marker line")),
            _ => Err(format!("`{marker}` appears {} times", hits.len())),
        }
    };
    let (begin, end) = (find(BEGIN)?, find(END)?);
    if end < begin {
        return Err(format!("`{END}` comes before `{BEGIN}`"));
    }
    let table: Vec<(usize, &str)> = (begin + 1..end)
        .map(|i| (i + 1, lines[i]))
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let row_cells = |(n, l): (usize, &str)| -> Result<Vec<String>, String> {
        match cells(l) {
            Some(c) if c.len() == 4 => Ok(c),
            Some(c) => Err(format!(
                "line {n}: a table row has 4 cells (layer | module | holds | may import), this has {}",
                c.len()
            )),
            None => Err(format!(
                "line {n}: not a table row (rows start and end with `|`)"
            )),
        }
    };
    let mut it = table.into_iter();
    let header = it
        .next()
        .ok_or_else(|| "the layer table between the markers is empty".to_string())?;
    let head = row_cells(header)?;
    let want = ["layer", "module", "holds", "may import"];
    if !head
        .iter()
        .map(|c| c.to_lowercase())
        .eq(want.iter().map(|s| s.to_string()))
    {
        return Err(format!(
            "line {}: the header is {head:?}, expected {want:?}",
            header.0
        ));
    }
    let sep = it
        .next()
        .ok_or_else(|| "the layer table has no separator row".to_string())?;
    let sep_ok = row_cells(sep)?.iter().all(|c| {
        let c = c.trim_start_matches(':').trim_end_matches(':');
        !c.is_empty() && c.chars().all(|ch| ch == '-')
    });
    if !sep_ok {
        return Err(format!(
            "line {}: expected the `|---|` separator row",
            sep.0
        ));
    }
    let mut rows = BTreeMap::new();
    for (n, l) in it {
        let c = row_cells((n, l))?;
        if c[0].parse::<u32>().is_err() {
            return Err(format!("line {n}: layer {:?} is not a number", c[0]));
        }
        let module = match backticked_path(&c[1]) {
            Some(p) if p.len() == 1 => p[0].clone(),
            _ => {
                return Err(format!(
                    "line {n}: module {:?} is not one backticked top-level module like `config`",
                    c[1]
                ))
            }
        };
        let allowed = parse_allowed(&c[3]).map_err(|e| format!("line {n}: {e}"))?;
        let row = Row {
            module: module.clone(),
            allowed,
            line: n,
        };
        if let Some(old) = rows.insert(module.clone(), row) {
            return Err(format!(
                "line {n}: module `{module}` already has a row (line {})",
                old.line
            ));
        }
    }
    if rows.is_empty() {
        return Err("the layer table has no rows".into());
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// Reading paths out of Rust source
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    PathSep,
    Punct(char),
    /// A string, char or number literal, or a lifetime: breaks any path.
    Lit,
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
}

/// Tokens of `src`, without comments; literals collapse to [`Tok::Lit`].
fn lex(src: &str) -> Result<Vec<Token>, String> {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    let n = c.len();
    let (mut i, mut line) = (0, 1);
    let mut out = Vec::new();
    // Skips a "…" string whose opening quote is at i; returns the index after it.
    let string = |mut i: usize, line: &mut usize| -> Result<usize, String> {
        let start = *line;
        i += 1;
        loop {
            match c.get(i) {
                None => return Err(format!("line {start}: unterminated string literal")),
                Some('\\') => {
                    if at(i + 1) == '\n' {
                        *line += 1;
                    }
                    i += 2;
                }
                Some('"') => return Ok(i + 1),
                Some('\n') => {
                    *line += 1;
                    i += 1;
                }
                Some(_) => i += 1,
            }
        }
    };
    // Skips a char literal whose opening quote is at i.
    let char_lit = |mut i: usize, line: usize| -> Result<usize, String> {
        i += 1;
        if at(i) == '\\' {
            i += 2;
        } else {
            i += 1;
        }
        while i < n && c[i] != '\'' && c[i] != '\n' {
            i += 1;
        }
        if at(i) != '\'' {
            return Err(format!("line {line}: unterminated char literal"));
        }
        Ok(i + 1)
    };
    while i < n {
        let ch = c[i];
        let line_here = line;
        match ch {
            '\n' => {
                line += 1;
                i += 1;
            }
            _ if ch.is_whitespace() => i += 1,
            '/' if at(i + 1) == '/' => {
                while i < n && c[i] != '\n' {
                    i += 1;
                }
            }
            '/' if at(i + 1) == '*' => {
                let mut depth = 1;
                i += 2;
                while depth > 0 {
                    match (c.get(i), at(i + 1)) {
                        (None, _) => {
                            return Err(format!("line {line_here}: unterminated block comment"))
                        }
                        (Some('/'), '*') => {
                            depth += 1;
                            i += 2;
                        }
                        (Some('*'), '/') => {
                            depth -= 1;
                            i += 2;
                        }
                        (Some('\n'), _) => {
                            line += 1;
                            i += 1;
                        }
                        _ => i += 1,
                    }
                }
            }
            '"' => {
                i = string(i, &mut line)?;
                out.push(Token {
                    tok: Tok::Lit,
                    line: line_here,
                });
            }
            '\'' => {
                // 'x', '\n', '\u{..}' are chars; 'a (not closed two chars on) is a lifetime.
                if at(i + 1) == '\\' || at(i + 2) == '\'' {
                    i = char_lit(i, line)?;
                } else {
                    i += 1;
                    while i < n && (c[i].is_alphanumeric() || c[i] == '_') {
                        i += 1;
                    }
                }
                out.push(Token {
                    tok: Tok::Lit,
                    line: line_here,
                });
            }
            _ if ch.is_alphabetic() || ch == '_' => {
                let start = i;
                while i < n && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
                let word: String = c[start..i].iter().collect();
                let raw_string_follows = {
                    let mut j = i;
                    while at(j) == '#' {
                        j += 1;
                    }
                    at(j) == '"'
                };
                if matches!(word.as_str(), "r" | "br" | "cr") && raw_string_follows {
                    let mut hashes = 0;
                    while at(i) == '#' {
                        hashes += 1;
                        i += 1;
                    }
                    i += 1; // the opening quote
                    loop {
                        match c.get(i) {
                            None => {
                                return Err(format!(
                                    "line {line_here}: unterminated raw string literal"
                                ))
                            }
                            Some('"') if (1..=hashes).all(|k| at(i + k) == '#') => {
                                i += 1 + hashes;
                                break;
                            }
                            Some('\n') => {
                                line += 1;
                                i += 1;
                            }
                            Some(_) => i += 1,
                        }
                    }
                    out.push(Token {
                        tok: Tok::Lit,
                        line: line_here,
                    });
                } else if word == "r"
                    && at(i) == '#'
                    && (at(i + 1).is_alphabetic() || at(i + 1) == '_')
                {
                    // A raw identifier, r#type.
                    let start = i + 1;
                    i += 1;
                    while i < n && (c[i].is_alphanumeric() || c[i] == '_') {
                        i += 1;
                    }
                    out.push(Token {
                        tok: Tok::Ident(c[start..i].iter().collect()),
                        line: line_here,
                    });
                } else if matches!(word.as_str(), "b" | "c") && at(i) == '"' {
                    i = string(i, &mut line)?;
                    out.push(Token {
                        tok: Tok::Lit,
                        line: line_here,
                    });
                } else if word == "b" && at(i) == '\'' {
                    i = char_lit(i, line)?;
                    out.push(Token {
                        tok: Tok::Lit,
                        line: line_here,
                    });
                } else {
                    out.push(Token {
                        tok: Tok::Ident(word),
                        line: line_here,
                    });
                }
            }
            _ if ch.is_ascii_digit() => {
                while i < n
                    && (c[i].is_alphanumeric()
                        || c[i] == '_'
                        || (c[i] == '.' && at(i + 1).is_ascii_digit()))
                {
                    i += 1;
                }
                out.push(Token {
                    tok: Tok::Lit,
                    line: line_here,
                });
            }
            ':' if at(i + 1) == ':' => {
                i += 2;
                out.push(Token {
                    tok: Tok::PathSep,
                    line: line_here,
                });
            }
            _ => {
                i += 1;
                out.push(Token {
                    tok: Tok::Punct(ch),
                    line: line_here,
                });
            }
        }
    }
    Ok(out)
}

/// One path named by the code, from the crate root.
#[derive(Debug, Clone, PartialEq)]
struct Named {
    /// Segments below `crate`: `crate::a::b` → `["a", "b"]`.
    path: Vec<String>,
    /// Line of the path's last segment (the item, in a multi-line group).
    line: usize,
    /// The path as written when it was a `super::…` path.
    written: Option<String>,
}

fn ident(toks: &[Token], k: usize) -> Option<&str> {
    match toks.get(k) {
        Some(Token {
            tok: Tok::Ident(s), ..
        }) => Some(s),
        _ => None,
    }
}

fn is(toks: &[Token], k: usize, t: &Tok) -> bool {
    toks.get(k).is_some_and(|x| x.tok == *t)
}

/// Reads the path (tree) starting at `toks[k]` below `prefix`, pushing every leaf: `a::b`,
/// `a::{b, c::{d, e}}`, `a::*`, `a::{self, b}`, `a::b as c`. Returns the index after it.
fn path_tree(toks: &[Token], mut k: usize, prefix: Vec<String>, out: &mut Vec<Named>) -> usize {
    let mut path = prefix;
    loop {
        let Some(t) = toks.get(k) else {
            return k;
        };
        match &t.tok {
            Tok::Ident(s) => {
                if s != "self" {
                    path.push(s.clone());
                }
                let line = t.line;
                k += 1;
                let next_is_segment = is(toks, k, &Tok::PathSep)
                    && (ident(toks, k + 1).is_some()
                        || is(toks, k + 1, &Tok::Punct('{'))
                        || is(toks, k + 1, &Tok::Punct('*')));
                if next_is_segment {
                    k += 1;
                    continue;
                }
                if ident(toks, k) == Some("as") {
                    k += 2;
                }
                out.push(Named {
                    path,
                    line,
                    written: None,
                });
                return k;
            }
            Tok::Punct('*') => {
                out.push(Named {
                    path,
                    line: t.line,
                    written: None,
                });
                return k + 1;
            }
            Tok::Punct('{') => {
                k += 1;
                loop {
                    if is(toks, k, &Tok::Punct('}')) {
                        return k + 1;
                    }
                    let before = k;
                    k = path_tree(toks, k, path.clone(), out);
                    if is(toks, k, &Tok::Punct(',')) {
                        k += 1;
                    } else if !is(toks, k, &Tok::Punct('}')) || k == before {
                        return k; // malformed group: stop here, the scan goes on after it
                    }
                }
            }
            _ => return k,
        }
    }
}

/// The module path of a source file: `src/track/plane/rolling.rs` → `track::plane::rolling`,
/// `src/track/plane/mod.rs` → `track::plane`.
fn file_module(file: &str) -> Option<Vec<String>> {
    let rel = file.strip_prefix("src/")?.strip_suffix(".rs")?;
    let mut segs: Vec<String> = rel.split('/').map(str::to_string).collect();
    if segs.last().is_some_and(|s| s == "mod") {
        segs.pop();
    }
    (!segs.is_empty()).then_some(segs)
}

/// What one file's code names: every `crate::…` path and every `super::…` path (resolved),
/// plus the modules declared inline (`mod name { … }`). A `super::` that climbs above the crate
/// root is returned as an error line.
struct Scan {
    named: Vec<Named>,
    inline_modules: Vec<Vec<String>>,
    errors: Vec<(usize, String)>,
}

fn scan(module: &[String], text: &str) -> Result<Scan, String> {
    let toks = lex(text)?;
    let mut s = Scan {
        named: Vec::new(),
        inline_modules: Vec::new(),
        errors: Vec::new(),
    };
    let mut depth = 0usize;
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut k = 0;
    while k < toks.len() {
        let prev = k.checked_sub(1).map(|p| &toks[p].tok);
        match &toks[k].tok {
            Tok::Punct('{') => {
                depth += 1;
                if k >= 2 && ident(&toks, k - 2) == Some("mod") {
                    if let Some(name) = ident(&toks, k - 1) {
                        inline.push((name.to_string(), depth));
                        let mut m = module.to_vec();
                        m.extend(inline.iter().map(|(n, _)| n.clone()));
                        s.inline_modules.push(m);
                    }
                }
                k += 1;
            }
            Tok::Punct('}') => {
                if inline.last().is_some_and(|&(_, d)| d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
                k += 1;
            }
            Tok::Ident(w)
                if w == "crate"
                    && is(&toks, k + 1, &Tok::PathSep)
                    && prev != Some(&Tok::Punct('$')) =>
            {
                k = path_tree(&toks, k + 2, Vec::new(), &mut s.named).max(k + 2);
            }
            Tok::Ident(w)
                if w == "super"
                    && is(&toks, k + 1, &Tok::PathSep)
                    && prev != Some(&Tok::PathSep) =>
            {
                let line = toks[k].line;
                let mut here = module.to_vec();
                here.extend(inline.iter().map(|(n, _)| n.clone()));
                let mut ups = 0;
                let mut j = k;
                while ident(&toks, j) == Some("super") && is(&toks, j + 1, &Tok::PathSep) {
                    ups += 1;
                    j += 2;
                }
                if ups > here.len() {
                    s.errors.push((
                        line,
                        format!("{} climbs above the crate root", "super::".repeat(ups)),
                    ));
                    k = j;
                    continue;
                }
                let base = here[..here.len() - ups].to_vec();
                let from = s.named.len();
                k = path_tree(&toks, j, base.clone(), &mut s.named).max(j);
                for n in &mut s.named[from..] {
                    let rest = n.path[base.len()..].join("::");
                    n.written = Some(format!("{}{rest}", "super::".repeat(ups)));
                }
            }
            _ => k += 1,
        }
    }
    Ok(s)
}

// ---------------------------------------------------------------------------------------------
// The check
// ---------------------------------------------------------------------------------------------

/// One failure: `file:line: message`, or `file: message` when no line applies.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Violation {
    file: String,
    line: Option<usize>,
    message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

/// Checks the `files` (`("src/…/x.rs", text)`) against the layer table in `doc` (the text of
/// [`DOC`]). `Err` when the table itself cannot be read; otherwise every violation, sorted
/// (table problems first, then by file and line).
fn check_layering(doc: &str, files: &[(String, String)]) -> Result<Vec<Violation>, String> {
    let rows = parse_table(doc)?;
    let mut table_problems = Vec::new();
    let mut violations = Vec::new();
    // Every module that has source: files, their parent folders, and inline `mod x { … }`.
    let mut modules: BTreeSet<Vec<String>> = BTreeSet::new();
    let mut scans = Vec::new();
    for (file, text) in files {
        if EXEMPT.contains(&file.as_str()) {
            continue;
        }
        let Some(module) = file_module(file) else {
            return Err(format!("{file}: not a `src/…/*.rs` source file"));
        };
        for n in 1..=module.len() {
            modules.insert(module[..n].to_vec());
        }
        match scan(&module, text) {
            Ok(s) => {
                modules.extend(s.inline_modules.iter().cloned());
                scans.push((file, module, s));
            }
            Err(e) => violations.push(Violation {
                file: file.clone(),
                line: None,
                message: format!("cannot be read as Rust: {e}"),
            }),
        }
    }
    for row in rows.values() {
        let doc_line = |message: String| Violation {
            file: DOC.to_string(),
            line: Some(row.line),
            message,
        };
        if !modules.contains(&vec![row.module.clone()]) {
            table_problems.push(doc_line(format!(
                "row `{}` names a module with no file or folder under src/",
                row.module
            )));
        }
        if let Allowed::Paths(entries) = &row.allowed {
            for e in entries.iter().filter(|e| !modules.contains(*e)) {
                table_problems.push(doc_line(format!(
                    "row `{}` may import `{}`, which is no module under src/",
                    row.module,
                    e.join("::")
                )));
            }
        }
    }
    for (file, module, s) in scans {
        let owner = &module[0];
        let Some(row) = rows.get(owner) else {
            violations.push(Violation {
                file: file.clone(),
                line: None,
                message: format!("module `{owner}` has no row in {DOC}"),
            });
            continue;
        };
        for (line, e) in &s.errors {
            violations.push(Violation {
                file: file.clone(),
                line: Some(*line),
                message: e.clone(),
            });
        }
        for n in &s.named {
            if n.path.first() == Some(owner) || row.allows(&n.path) {
                continue;
            }
            let shown = std::iter::once("crate")
                .chain(n.path.iter().map(String::as_str))
                .collect::<Vec<_>>()
                .join("::");
            let written = n
                .written
                .as_ref()
                .map(|w| format!(" (written {w})"))
                .unwrap_or_default();
            violations.push(Violation {
                file: file.clone(),
                line: Some(n.line),
                message: format!("imports {shown}{written} — rule: {}", row.rule()),
            });
        }
    }
    violations.sort();
    violations.dedup();
    table_problems.extend(violations);
    Ok(table_problems)
}

// ---------------------------------------------------------------------------------------------
// The repository
// ---------------------------------------------------------------------------------------------

fn rust_files(dir: &Path, rel: &str, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let rel = format!("{rel}/{name}");
        if path.is_dir() {
            rust_files(&path, &rel, out);
        } else if name.ends_with(".rs") {
            let text = fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
            out.push((rel, text));
        }
    }
}

#[test]
fn layering_follows_the_architecture_table() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc =
        fs::read_to_string(root.join(DOC)).unwrap_or_else(|e| panic!("cannot read {DOC}: {e}"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), "src", &mut files);
    for exempt in EXEMPT {
        assert!(
            files.iter().any(|(f, _)| f == exempt),
            "{exempt} is listed as exempt but does not exist: update EXEMPT in tests/test_layering.rs"
        );
    }
    assert!(
        files.len() > EXEMPT.len(),
        "no module sources found under src/"
    );
    let violations =
        check_layering(&doc, &files).unwrap_or_else(|e| panic!("{DOC}: layer table: {e}"));
    if !violations.is_empty() {
        for v in &violations {
            eprintln!("{v}");
        }
        panic!(
            "{} layering violation(s): each import must be allowed by its module's row in {DOC}",
            violations.len()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The checker on in-memory inputs
// ---------------------------------------------------------------------------------------------

mod checker {
    use super::*;

    const TABLE: &str = "\
# Fake

<!-- layers: begin -->
| layer | module | holds | may import |
|---|---|---|---|
| 0 | `config` | the case | — |
| 1 | `track` | the track, with `TimeTrack` | `config` |
| 2 | `vehicle` | vehicles | `config`, `track::beam::element` |
| 3 | `run` | commands | `*` |
<!-- layers: end -->

prose after the table
";

    fn source(extra: &[(&str, &str)]) -> Vec<(String, String)> {
        let mut files = vec![
            ("src/lib.rs", "pub mod config; use crate::run::X;"),
            ("src/config/mod.rs", "pub struct Config;"),
            ("src/track/mod.rs", "pub mod beam; pub mod plane;"),
            ("src/track/beam/mod.rs", "pub mod element;"),
            ("src/track/beam/element.rs", "pub struct X;"),
            ("src/track/plane.rs", "pub struct P;"),
            ("src/vehicle.rs", "use crate::config::Config;"),
            (
                "src/run/mod.rs",
                "use crate::vehicle::V; use crate::track::plane::P;",
            ),
        ];
        files.extend_from_slice(extra);
        files
            .into_iter()
            .map(|(p, t)| (p.to_string(), t.to_string()))
            .collect()
    }

    fn lines(doc: &str, extra: &[(&str, &str)]) -> Vec<String> {
        check_layering(doc, &source(extra))
            .expect("table parses")
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    #[test]
    fn the_fake_tree_is_clean() {
        assert_eq!(lines(TABLE, &[]), Vec::<String>::new());
    }

    #[test]
    fn a_forbidden_import_names_file_line_path_and_rule() {
        let text = "//! doc\n\nuse crate::config::Config;\nuse crate::run::Progress;\n";
        assert_eq!(
            lines(TABLE, &[("src/track/beam/explicit.rs", text)]),
            ["src/track/beam/explicit.rs:4: imports crate::run::Progress — rule: track may import config"]
        );
        assert_eq!(
            lines(TABLE, &[("src/config/load.rs", "pub use crate::track::T;")]),
            ["src/config/load.rs:1: imports crate::track::T — rule: config may import nothing outside itself"]
        );
    }

    #[test]
    fn a_grouped_multi_line_use_is_expanded() {
        let text = "use crate::{\n    config::Config,\n    run::{\n        a::B,\n        self,\n        c::*,\n    },\n    track::beam::element::{X as Y, Z},\n    track::plane::P,\n};\n";
        assert_eq!(
            lines(TABLE, &[("src/vehicle/bogie.rs", text)]),
            [
                "src/vehicle/bogie.rs:4: imports crate::run::a::B — rule: vehicle may import config, track::beam::element",
                "src/vehicle/bogie.rs:5: imports crate::run — rule: vehicle may import config, track::beam::element",
                "src/vehicle/bogie.rs:6: imports crate::run::c — rule: vehicle may import config, track::beam::element",
                "src/vehicle/bogie.rs:9: imports crate::track::plane::P — rule: vehicle may import config, track::beam::element",
            ]
        );
    }

    #[test]
    fn inline_paths_in_expressions_and_types_are_checked() {
        let text = "fn f(x: crate::run::Cpu) -> Result<(), crate::run::E> {\n    crate::run::placement::pin::<u8>(x);\n    let _ = crate::config::Config;\n    Ok(())\n}\n";
        assert_eq!(
            lines(TABLE, &[("src/track/pin.rs", text)]),
            [
                "src/track/pin.rs:1: imports crate::run::Cpu — rule: track may import config",
                "src/track/pin.rs:1: imports crate::run::E — rule: track may import config",
                "src/track/pin.rs:2: imports crate::run::placement::pin — rule: track may import config",
            ]
        );
    }

    #[test]
    fn comments_and_strings_are_not_code() {
        let text = r####"//! See [`crate::run::Doc`].
/// Uses `crate::run::Item`:
/// ```
/// use crate::run::Example;
/// ```
// use crate::run::Commented;
/* use crate::run::Block; /* nested crate::run::Nested */ still crate::run::Comment */
const A: &str = "use crate::run::InString; \" crate::run::Escaped";
const B: &str = r#"crate::run::Raw "quoted" "#;
const C: &[u8] = b"crate::run::Bytes";
const Q: char = '"';
const R: char = '\'';
const S: &str = "multi
line crate::run::Multi";
fn f<'a>(x: &'a str) -> &'a str { x }
macro_rules! m { () => { $crate::run::Macro }; }
use crate::run::Real;
"####;
        assert_eq!(
            lines(TABLE, &[("src/track/doc.rs", text)]),
            ["src/track/doc.rs:17: imports crate::run::Real — rule: track may import config"]
        );
    }

    #[test]
    fn a_deep_allowed_path_passes_and_a_sibling_fails() {
        let text = "use crate::track::beam::element::X;\nuse crate::track::beam::element;\nuse crate::track::beam::elements::Y;\nuse crate::track::beam;\nuse crate::track::plane::P;\n";
        let rule = "rule: vehicle may import config, track::beam::element";
        assert_eq!(
            lines(TABLE, &[("src/vehicle/wheel.rs", text)]),
            [
                format!("src/vehicle/wheel.rs:3: imports crate::track::beam::elements::Y — {rule}"),
                format!("src/vehicle/wheel.rs:4: imports crate::track::beam — {rule}"),
                format!("src/vehicle/wheel.rs:5: imports crate::track::plane::P — {rule}"),
            ]
        );
    }

    #[test]
    fn super_paths_are_resolved_and_checked_when_they_leave_the_module() {
        let text = "use super::element::X;\nuse super::super::plane::P;\nuse super::super::super::config::Config;\nuse super::super::super::run::R;\nmod tests {\n    use super::super::Z;\n    use super::super::super::super::run::Q;\n}\n";
        assert_eq!(
            lines(TABLE, &[("src/track/beam/kernel.rs", text)]),
            [
                "src/track/beam/kernel.rs:4: imports crate::run::R (written super::super::super::run::R) — rule: track may import config",
                "src/track/beam/kernel.rs:7: imports crate::run::Q (written super::super::super::super::run::Q) — rule: track may import config",
            ]
        );
        assert_eq!(
            lines(TABLE, &[("src/config/x.rs", "use super::super::super::Y;")]),
            ["src/config/x.rs:1: super::super::super:: climbs above the crate root"]
        );
    }

    #[test]
    fn the_crate_root_and_binary_are_exempt_and_star_allows_anything() {
        let extra = [
            ("src/main.rs", "use crate::track::plane::P;"),
            ("src/launch.rs", "use crate::track::plane::P;"),
            (
                "src/run/all.rs",
                "use crate::{config::C, track::plane::P, vehicle::V};",
            ),
        ];
        assert_eq!(lines(TABLE, &extra), Vec::<String>::new());
    }

    #[test]
    fn a_module_without_a_row_fails() {
        assert_eq!(
            lines(TABLE, &[("src/foo.rs", "use crate::config::C;")]),
            ["src/foo.rs: module `foo` has no row in docs/architecture.md"]
        );
    }

    #[test]
    fn a_row_or_entry_without_source_fails() {
        let doc = TABLE.replace(
            "| 3 | `run` | commands | `*` |",
            "| 3 | `run` | commands | `*` |\n| 3 | `ghost` | nothing | `track::beam::kernel`, `config` |",
        );
        assert_eq!(
            lines(&doc, &[]),
            [
                "docs/architecture.md:10: row `ghost` names a module with no file or folder under src/",
                "docs/architecture.md:10: row `ghost` may import `track::beam::kernel`, which is no module under src/",
            ]
        );
    }

    #[test]
    fn a_missing_or_malformed_table_is_an_error() {
        let err = |doc: &str| check_layering(doc, &source(&[])).unwrap_err();
        assert!(err("no table here").contains("no `<!-- layers: begin -->` marker"));
        assert!(err(&TABLE.replace(END, "")).contains("no `<!-- layers: end -->` marker"));
        assert!(err(&TABLE.replace(
            "| 1 | `track` | the track, with `TimeTrack` | `config` |",
            "| 1 | `track` | `config` |"
        ))
        .contains("line 7: a table row has 4 cells"));
        assert!(
            err(&TABLE.replace("`config`, `track::beam::element`", "config"))
                .contains("line 8: *may import* entry \"config\"")
        );
        assert!(err(&TABLE.replace(
            "| 0 | `config` | the case | — |",
            "| 0 | `config` | the case |  |"
        ))
        .contains("line 6: the *may import* cell is empty"));
        assert!(err(&TABLE.replace("|---|---|---|---|\n", ""))
            .contains("expected the `|---|` separator row"));
        assert!(
            err(&TABLE.replace("`run` | commands", "`config` | commands"))
                .contains("module `config` already has a row")
        );
        let header_only = "<!-- layers: begin -->\n| layer | module | holds | may import |\n|---|---|---|---|\n<!-- layers: end -->\n";
        assert!(err(header_only).contains("no rows"));
    }
}
