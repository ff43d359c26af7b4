//! The layer order written in `src/lib.rs`'s module docs holds in the code: every
//! `crate::<module>` path in `src/` (in `use` lines, `use crate::{a, b}` groups and inline
//! paths, and `super::` paths that climb out of their top-level module) points at a module
//! on a lower floor. The order is read from lib.rs, never restated here.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Top-level module -> floor, as `//! - floor N: `a`, `b` — what they hold` lines say.
fn parse_layers(lib_rs: &str) -> BTreeMap<String, u32> {
    let mut floors = BTreeMap::new();
    for line in lib_rs.lines() {
        let Some(rest) = line.trim_start().strip_prefix("//! - floor ") else {
            continue;
        };
        let (number, rest) = rest
            .split_once(':')
            .unwrap_or_else(|| panic!("a floor line without ':': {line}"));
        let floor: u32 = number
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("a floor line without a number: {line}"));
        // The names are the backticked words before the dash that starts the description.
        let names = rest.split('—').next().unwrap_or("");
        for name in names.split('`').skip(1).step_by(2) {
            let before = floors.insert(name.to_string(), floor);
            assert!(
                before.is_none(),
                "`{name}` is listed twice in lib.rs's layers"
            );
        }
    }
    floors
}

/// The source with comments, string and char literals blanked (newlines kept), so only
/// code is searched and line numbers still match.
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut i = 0;
    while i < c.len() {
        let at = |k: usize| c.get(k).copied().unwrap_or('\0');
        if at(i) == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                blank(&mut out, c[i]);
                i += 1;
            }
        } else if at(i) == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if at(i) == '/' && at(i + 1) == '*' {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if at(i) == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
        } else if (at(i) == 'r' || (at(i) == 'b' && at(i + 1) == 'r'))
            && (i == 0 || !ident(c[i - 1]))
            && {
                let mut k = i + if at(i) == 'b' { 2 } else { 1 };
                while at(k) == '#' {
                    k += 1;
                }
                at(k) == '"'
            }
        {
            // Raw string: r"..", r#".."#, br#".."#.
            let mut k = i + if at(i) == 'b' { 2 } else { 1 };
            let mut hashes = 0;
            while at(k) == '#' {
                hashes += 1;
                k += 1;
            }
            k += 1;
            loop {
                if k >= c.len() {
                    break;
                }
                if c[k] == '"' && (1..=hashes).all(|h| at(k + h) == '#') {
                    k += 1 + hashes;
                    break;
                }
                k += 1;
            }
            for &ch in &c[i..k.min(c.len())] {
                blank(&mut out, ch);
            }
            i = k;
        } else if at(i) == '"' {
            blank(&mut out, c[i]);
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    blank(&mut out, c[i]);
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
            if i < c.len() {
                blank(&mut out, c[i]);
                i += 1;
            }
        } else if at(i) == '\'' && (at(i + 1) == '\\' || at(i + 2) == '\'') {
            // A char literal ('x', '\n', '\u{..}'); a lifetime has no closing quote.
            let mut k = i + 1;
            if at(k) == '\\' {
                k += 2;
            } else {
                k += 1;
            }
            while k < c.len() && c[k] != '\'' && c[k] != '\n' {
                k += 1;
            }
            for &ch in &c[i..(k + 1).min(c.len())] {
                blank(&mut out, ch);
            }
            i = k + 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    PathSep,
    Open,
    Close,
    Comma,
    Other,
}

/// Tokens of code (see [`code_only`]) with their 1-based line.
fn tokens(code: &str) -> Vec<(Tok, usize)> {
    let c: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push((Tok::Ident(c[start..i].iter().collect()), line));
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_' || c[i] == '.') {
                i += 1;
            }
            out.push((Tok::Other, line));
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push((Tok::PathSep, line));
            i += 2;
        } else {
            out.push((
                match ch {
                    '{' => Tok::Open,
                    '}' => Tok::Close,
                    ',' => Tok::Comma,
                    _ => Tok::Other,
                },
                line,
            ));
            i += 1;
        }
    }
    out
}

/// The first names of the items of a `{ a::x, b, c::{..} }` group starting at `open`.
fn group_heads(toks: &[(Tok, usize)], open: usize) -> Vec<(String, usize)> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut expect_head = true;
    for (tok, line) in &toks[open..] {
        match tok {
            Tok::Open => {
                depth += 1;
                if depth == 1 {
                    expect_head = true;
                }
            }
            Tok::Close => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            Tok::Comma if depth == 1 => expect_head = true,
            Tok::Ident(name) if depth == 1 && expect_head => {
                heads.push((name.clone(), *line));
                expect_head = false;
            }
            _ if depth == 1 => expect_head = false,
            _ => {}
        }
    }
    heads
}

/// The module path of a file under `src/`: `sensor/physics.rs` -> `[sensor, physics]`,
/// `sensor/mod.rs` -> `[sensor]`, `lib.rs` -> `[]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// Every top-level module a file's code names, with the line: `crate::x`, the heads of
/// `crate::{..}` and `super::` paths that climb to the crate root (inline `mod m { .. }`
/// blocks count as a level).
fn crate_paths(rel: &Path, src: &str) -> Vec<(String, usize)> {
    let file_mod = module_path(rel);
    let toks = tokens(&code_only(src));
    let ident = |k: usize| match toks.get(k) {
        Some((Tok::Ident(s), _)) => Some(s.as_str()),
        _ => None,
    };
    let sep = |k: usize| matches!(toks.get(k), Some((Tok::PathSep, _)));
    let mut found = Vec::new();
    // Inline modules open here: (name, brace depth inside them).
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0;
    let mut k = 0;
    while k < toks.len() {
        match &toks[k].0 {
            Tok::Open => {
                depth += 1;
                if k >= 2 && ident(k - 2) == Some("mod") {
                    inline.push((ident(k - 1).unwrap_or("").to_string(), depth));
                }
            }
            Tok::Close => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            _ => {}
        }
        let path_start = k == 0 || !sep(k - 1);
        // Where the named path goes on from the crate root, if it starts there.
        let mut from_root = None;
        if path_start && ident(k) == Some("crate") && sep(k + 1) {
            from_root = Some(k + 2);
        } else if path_start && ident(k) == Some("super") && sep(k + 1) {
            let mut ups = 0;
            let mut j = k;
            while ident(j) == Some("super") && sep(j + 1) {
                ups += 1;
                j += 2;
            }
            let here = file_mod.len() + inline.len();
            if ups >= here {
                from_root = Some(j);
            }
        }
        if let Some(j) = from_root {
            match toks.get(j) {
                Some((Tok::Ident(name), line)) => found.push((name.clone(), *line)),
                Some((Tok::Open, _)) => found.extend(group_heads(&toks, j)),
                _ => {}
            }
        }
        k += 1;
    }
    found.retain(|(name, _)| name != "self");
    found
}

/// Every way the files break the layers of `lib_rs`, as `src/file:line: why`. Files are
/// `(path under src/, text)`.
fn violations(lib_rs: &str, files: &[(PathBuf, String)]) -> Vec<String> {
    let floors = parse_layers(lib_rs);
    assert!(
        !floors.is_empty(),
        "lib.rs lists no layers ('//! - floor N: `module`')"
    );
    let mut out = Vec::new();
    for (rel, src) in files {
        let Some(own) = module_path(rel).first().cloned() else {
            continue; // lib.rs itself declares the modules
        };
        let shown = format!("src/{}", rel.display());
        let Some(&own_floor) = floors.get(&own) else {
            out.push(format!(
                "{shown}: module `{own}` is not in lib.rs's layer list"
            ));
            continue;
        };
        for (target, line) in crate_paths(rel, src) {
            if target == own {
                continue;
            }
            match floors.get(&target) {
                None => out.push(format!(
                    "{shown}:{line}: `crate::{target}` is not in lib.rs's layer list"
                )),
                Some(&floor) if floor >= own_floor => out.push(format!(
                    "{shown}:{line}: `{own}` (floor {own_floor}) uses `crate::{target}` \
                     (floor {floor}); a module may use only lower floors"
                )),
                Some(_) => {}
            }
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_uses_a_module_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib_rs = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    paths.sort();
    let files: Vec<(PathBuf, String)> = paths
        .iter()
        .map(|p| {
            (
                p.strip_prefix(&src).unwrap().to_path_buf(),
                std::fs::read_to_string(p).unwrap(),
            )
        })
        // main.rs is the binary: it reaches the library as `imubench::`, from outside.
        .filter(|(rel, _)| rel != Path::new("main.rs"))
        .collect();
    assert!(files.len() > 20, "src/ looks empty: {}", files.len());
    // The scan must see the crate's imports: one that found none would pass vacuously.
    let edges: usize = files
        .iter()
        .map(|(rel, src)| {
            let own = module_path(rel).first().cloned();
            crate_paths(rel, src)
                .iter()
                .filter(|(target, _)| Some(target) != own.as_ref())
                .count()
        })
        .sum();
    assert!(
        edges >= 50,
        "only {edges} cross-module crate:: paths found in src/"
    );
    let bad = violations(&lib_rs, &files);
    assert!(
        bad.is_empty(),
        "imports against the layers of src/lib.rs:\n{}",
        bad.join("\n")
    );

    // Every module lib.rs declares is placed on a floor.
    let floors = parse_layers(&lib_rs);
    for line in code_only(&lib_rs).lines() {
        if let Some(name) = line
            .trim()
            .strip_prefix("pub mod ")
            .or(line.trim().strip_prefix("mod "))
        {
            let name = name.trim_end_matches(';').trim();
            assert!(
                floors.contains_key(name),
                "`{name}` is declared in lib.rs but not on a floor"
            );
        }
    }
}

#[test]
fn a_back_edge_in_a_sample_is_caught() {
    let lib_rs = "//! Layers:\n\
                  //! - floor 2: `top` — uses everything\n\
                  //! - floor 1: `mid`, `peer` — the middle\n\
                  //! - floor 0: `low`, `planned` — the bottom\n";
    let file = |rel: &str, text: &str| (PathBuf::from(rel), text.to_string());
    let files = vec![
        file(
            "top.rs",
            "use crate::{mid, low::x};\nfn f() { crate::peer::g(); }\n",
        ),
        // Not code: a comment, a string, a char and a raw string naming `crate::top`.
        file(
            "mid/mod.rs",
            "// crate::top\nconst S: &str = \"crate::top\";\nconst C: char = '{';\n\
             const R: &str = r#\"crate::top\"#;\nuse crate::low;\n",
        ),
        // Back-edges: a group, an inline path, a sideways use and super:: from a submodule.
        file("low.rs", "use crate::{planned, mid::{a, b}};\n"),
        file("peer.rs", "fn f<'a>(x: &'a u8) { crate::mid::g(x) }\n"),
        file(
            "mid/deep.rs",
            "use super::super::top::T;\nuse super::sibling;\nmod tests {\n    use super::super::low;\n    use super::super::super::top;\n}\n",
        ),
    ];
    let bad = violations(lib_rs, &files);
    assert_eq!(
        bad,
        [
            "src/low.rs:1: `low` (floor 0) uses `crate::planned` (floor 0); a module may use only lower floors",
            "src/low.rs:1: `low` (floor 0) uses `crate::mid` (floor 1); a module may use only lower floors",
            "src/peer.rs:1: `peer` (floor 1) uses `crate::mid` (floor 1); a module may use only lower floors",
            "src/mid/deep.rs:1: `mid` (floor 1) uses `crate::top` (floor 2); a module may use only lower floors",
            "src/mid/deep.rs:5: `mid` (floor 1) uses `crate::top` (floor 2); a module may use only lower floors",
        ],
        "{bad:#?}"
    );
}
