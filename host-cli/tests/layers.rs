//! The core's layers only point down (DESIGN.md, "core"): a test that reads the sources.
//!
//! Every `.rs` file under `core/src/<module>.rs` or `core/src/<module>/` is lexed (comments,
//! doc comments, string and char literals blanked out, so a doc link such as
//! ``[`crate::policy::Versus`]`` never counts), and every path that reaches the crate root —
//! `crate::x`, `$crate::x`, `use crate::{x, y::z}` groups, `super::super::x` chains that
//! climb to the root — is resolved to the top-level module it names (a re-export of
//! `lib.rs` or a `#[macro_export]` macro to the module that defines it). A reference from
//! module `m` to module `t` is allowed when `t` is in a lower layer than `m`, or in the same
//! layer, except that the systems of layer 2 must not import each other. `lib.rs` may
//! declare only modules of [`LAYERS`], so a new top-level module has to be placed in a layer
//! here first.
//!
//! Host only: it reads `../core/src` from this crate's directory.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The core's layers, lowest first: (name, modules).
const LAYERS: &[(&str, &[&str])] = &[
    ("foundation", &["math", "rng", "trace", "env", "batch"]),
    ("systems", &["grid", "pen", "pitch"]),
    ("policy", &["policy"]),
    ("learn", &["learn"]),
    ("rating", &["rating"]),
    ("drivers", &["train", "play"]),
    ("top", &["systems", "fixture"]),
];

/// Layers whose modules must not import one another (the three systems are independent).
const ISOLATED: &[&str] = &["systems"];

/// The layer index (0-based) of a top-level module.
fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, ms)| ms.contains(&module))
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// `src` with every comment and every string, byte-string, raw-string and char literal
/// replaced by spaces (newlines kept, so line numbers and byte offsets stay).
fn strip(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let prev_ident = i > 0 && is_ident_char(b[i - 1]);
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            let end = b[i..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(b.len(), |p| i + p);
            blank(&mut out, i, end);
            i = end;
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            // block comments nest
            let mut depth = 0;
            let mut j = i;
            while j < b.len() {
                if b[j] == b'/' && b.get(j + 1) == Some(&b'*') {
                    depth += 1;
                    j += 2;
                } else if b[j] == b'*' && b.get(j + 1) == Some(&b'/') {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j.min(b.len()));
            i = j;
        } else if !prev_ident && raw_string_start(b, i).is_some() {
            let (hashes, quote) = raw_string_start(b, i).unwrap();
            let mut j = quote + 1;
            let end = loop {
                if j >= b.len() {
                    break b.len();
                }
                if b[j] == b'"'
                    && b[j + 1..]
                        .iter()
                        .take(hashes)
                        .filter(|&&h| h == b'#')
                        .count()
                        == hashes
                {
                    break j + 1 + hashes;
                }
                j += 1;
            };
            blank(&mut out, i, end);
            i = end;
        } else if c == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(b.len());
            blank(&mut out, i, end);
            i = end;
        } else if c == b'\'' {
            // a char literal ('x', '\n', '\'', '\u{..}', 'é') or a lifetime / label ('a)
            if b.get(i + 1) == Some(&b'\\') {
                let mut j = i + 3;
                while j < b.len() && b[j] != b'\'' {
                    j += 1;
                }
                let end = (j + 1).min(b.len());
                blank(&mut out, i, end);
                i = end;
            } else {
                let ch_len = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                if b.get(i + 1 + ch_len) == Some(&b'\'') {
                    blank(&mut out, i, i + 2 + ch_len);
                    i += 2 + ch_len;
                } else {
                    i += 1;
                }
            }
        } else {
            i += 1;
        }
    }
    String::from_utf8(out).expect("only ASCII bytes were replaced, at char boundaries")
}

/// If a raw string (`r"`, `r#"`, `br#"`, `cr"`) starts at `i`: (number of `#`, index of the
/// opening quote).
fn raw_string_start(b: &[u8], i: usize) -> Option<(usize, usize)> {
    let mut j = i;
    if matches!(b.get(j), Some(b'b' | b'c')) {
        j += 1;
    }
    if b.get(j) != Some(&b'r') {
        return None;
    }
    j += 1;
    let hashes = b[j..].iter().take_while(|&&c| c == b'#').count();
    j += hashes;
    (b.get(j) == Some(&b'"')).then_some((hashes, j))
}

/// A lexer over stripped source: identifiers, `::`, and single punctuation bytes, each with
/// its byte offset.
fn tokens(s: &str) -> Vec<(usize, &str)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if is_ident_char(c) {
            let start = i;
            while i < b.len() && is_ident_char(b[i]) {
                i += 1;
            }
            out.push((start, &s[start..i]));
        } else if c == b':' && b.get(i + 1) == Some(&b':') {
            out.push((i, "::"));
            i += 2;
        } else {
            let len = s[i..].chars().next().map_or(1, char::len_utf8);
            out.push((i, &s[i..i + len]));
            i += len;
        }
    }
    out
}

/// One reference to the crate root: the top-level name it reaches, at a byte offset.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Reference {
    offset: usize,
    name: String,
}

/// The first segments of the items of a `{ ... }` group starting at token `open` (`self`
/// and `*` included as such); returns them with their offsets.
fn group_heads(toks: &[(usize, &str)], open: usize) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut depth = 0;
    let mut expect_head = true;
    for &(off, t) in &toks[open..] {
        match t {
            "{" => {
                depth += 1;
                if depth == 1 {
                    expect_head = true;
                }
                continue;
            }
            "}" => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
                continue;
            }
            "," if depth == 1 => {
                expect_head = true;
                continue;
            }
            _ => {}
        }
        if depth == 1 && expect_head {
            expect_head = false;
            if t != "r" && t != "#" {
                out.push((off, t.to_string()));
            }
        }
    }
    out
}

/// The segment after `::` at token `k` (`k` points at the `::`): either one name, or the
/// heads of a group.
fn heads_after(toks: &[(usize, &str)], k: usize) -> Vec<(usize, String)> {
    match toks.get(k + 1) {
        Some(&(_, "{")) => group_heads(toks, k + 1),
        // a raw identifier: r#name
        Some(&(_, "r")) if toks.get(k + 2).map(|t| t.1) == Some("#") => toks
            .get(k + 3)
            .map(|&(o, t)| vec![(o, t.to_string())])
            .unwrap_or_default(),
        Some(&(o, t)) => vec![(o, t.to_string())],
        None => Vec::new(),
    }
}

/// Every reference to the crate root in stripped source, for a file whose module is `depth`
/// levels below the root (inline `mod x { ... }` blocks add a level inside them).
fn references(stripped: &str, depth: usize) -> Vec<Reference> {
    let toks = tokens(stripped);
    let mut out = Vec::new();
    // inline module blocks: the brace depth at which each one opened
    let mut braces = 0usize;
    let mut inline: Vec<usize> = Vec::new();
    let mut k = 0;
    while k < toks.len() {
        let (_, t) = toks[k];
        match t {
            "{" => braces += 1,
            "}" => {
                braces = braces.saturating_sub(1);
                if inline.last() == Some(&braces) {
                    inline.pop();
                }
            }
            "mod" if toks.get(k + 2).map(|t| t.1) == Some("{") => {
                inline.push(braces);
            }
            "crate" if toks.get(k + 1).map(|t| t.1) == Some("::") => {
                // `crate::x`, `$crate::x` and `::crate` never occur otherwise; `pub(crate)`
                // has no `::` after it
                for (offset, name) in heads_after(&toks, k + 1) {
                    out.push(Reference { offset, name });
                }
                k += 2;
                continue;
            }
            "super" if k == 0 || toks[k - 1].1 != "::" => {
                // a chain super::super::...: does it climb to the root?
                let mut ups = 0;
                let mut j = k;
                while toks.get(j).map(|t| t.1) == Some("super")
                    && toks.get(j + 1).map(|t| t.1) == Some("::")
                {
                    ups += 1;
                    j += 2;
                }
                if ups > 0 && ups == depth + inline.len() {
                    for (offset, name) in heads_after(&toks, j - 1) {
                        out.push(Reference { offset, name });
                    }
                }
                k = j.max(k + 1);
                continue;
            }
            _ => {}
        }
        k += 1;
    }
    out
}

fn line_of(src: &str, offset: usize) -> usize {
    src[..offset].bytes().filter(|&c| c == b'\n').count() + 1
}

/// The modules declared at the top of `lib.rs` (`mod x;`, `pub mod x;`, `mod x { }`).
fn declared_modules(lib_stripped: &str) -> Vec<String> {
    let toks = tokens(lib_stripped);
    let mut out = Vec::new();
    let mut braces = 0usize;
    for (k, &(_, t)) in toks.iter().enumerate() {
        match t {
            "{" => braces += 1,
            "}" => braces = braces.saturating_sub(1),
            "mod" if braces == 0 => {
                if let Some(&(_, name)) = toks.get(k + 1) {
                    out.push(name.to_string());
                }
            }
            _ => {}
        }
    }
    out
}

/// The names `lib.rs` re-exports at the crate root, each with the module it comes from
/// (`pub use env::{Env, Status};` gives `Env -> env`, `Status -> env`).
fn root_reexports(lib_stripped: &str) -> BTreeMap<String, String> {
    let toks = tokens(lib_stripped);
    let mut out = BTreeMap::new();
    let mut k = 0;
    while k < toks.len() {
        if toks[k].1 == "use" {
            let end = toks[k..]
                .iter()
                .position(|t| t.1 == ";")
                .map_or(toks.len(), |p| k + p);
            let mut j = k + 1;
            if matches!(toks.get(j).map(|t| t.1), Some("crate" | "self"))
                && toks.get(j + 1).map(|t| t.1) == Some("::")
            {
                j += 2;
            }
            if let Some(&(_, module)) = toks.get(j) {
                for name in leaf_names(&toks[j..end]) {
                    out.insert(name, module.to_string());
                }
            }
            k = end;
        }
        k += 1;
    }
    out
}

/// The names a `use` tree binds (the last segment or its `as` alias of each leaf).
fn leaf_names(tree: &[(usize, &str)]) -> Vec<String> {
    let mut out = Vec::new();
    let mut last: Option<&str> = None;
    let mut k = 0;
    while k < tree.len() {
        let t = tree[k].1;
        match t {
            "::" => {}
            "{" => {}
            "," | "}" => {
                if let Some(l) = last.take() {
                    out.push(l.to_string());
                }
            }
            "as" => {
                last = tree.get(k + 1).map(|t| t.1);
                k += 1;
            }
            _ => last = Some(t),
        }
        k += 1;
    }
    if let Some(l) = last {
        out.push(l.to_string());
    }
    out.retain(|n| n != "self" && n != "*" && n != "_");
    out
}

/// `#[macro_export] macro_rules! name` in stripped source.
fn exported_macros(stripped: &str) -> Vec<String> {
    let toks = tokens(stripped);
    let mut out = Vec::new();
    for (k, &(_, t)) in toks.iter().enumerate() {
        if t == "macro_export" {
            let rest = &toks[k..];
            if let Some(p) = rest.iter().position(|t| t.1 == "macro_rules")
                && let Some(&(_, name)) = rest.get(p + 2)
            {
                out.push(name.to_string());
            }
        }
    }
    out
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("read {}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A source file of the core: its path relative to `core/src`, its top-level module and its
/// depth below the crate root.
struct Source {
    rel: String,
    module: String,
    depth: usize,
    text: String,
    stripped: String,
}

/// Where each file sits in the module tree, from the declarations (`mod x;`, with
/// `#[path = "..."]`) starting at `lib.rs`: relative path -> depth below the root.
fn declared_depths(src: &Path) -> BTreeMap<String, usize> {
    let mut depths = BTreeMap::new();
    // (file, depth of its module, directory its `mod x;` children live in)
    let mut stack = vec![(src.join("lib.rs"), 0usize, src.to_path_buf())];
    while let Some((file, depth, child_dir)) = stack.pop() {
        let Ok(text) = std::fs::read_to_string(&file) else {
            continue;
        };
        if let Ok(rel) = file.strip_prefix(src) {
            depths.insert(rel.to_string_lossy().replace('\\', "/"), depth);
        }
        let stripped = strip(&text);
        let toks = tokens(&stripped);
        let mut braces = 0usize;
        for (k, &(off, t)) in toks.iter().enumerate() {
            match t {
                "{" => braces += 1,
                "}" => braces = braces.saturating_sub(1),
                "mod" if braces == 0 && toks.get(k + 2).map(|t| t.1) == Some(";") => {
                    let name = toks[k + 1].1;
                    // a #[path = "..."] attribute since the previous item: found in the
                    // stripped text (not in a comment), its string read from the raw text
                    // (the offsets are the same)
                    let start = stripped[..off].rfind([';', '{', '}']).map_or(0, |p| p + 1);
                    let path_attr = stripped[start..off].find("path").and_then(|p| {
                        let a = &text[start + p..off];
                        let q1 = a.find('"')?;
                        let q2 = a[q1 + 1..].find('"')?;
                        Some(a[q1 + 1..q1 + 1 + q2].to_string())
                    });
                    let (child, grandchild_dir) = match path_attr {
                        Some(p) => {
                            // a file loaded by path is a mod-rs file: its children sit
                            // beside it
                            let f = file.parent().unwrap().join(p);
                            let d = f.parent().unwrap().to_path_buf();
                            (f, d)
                        }
                        None => {
                            let flat = child_dir.join(format!("{name}.rs"));
                            if flat.exists() {
                                (flat, child_dir.join(name))
                            } else {
                                (child_dir.join(name).join("mod.rs"), child_dir.join(name))
                            }
                        }
                    };
                    stack.push((child, depth + 1, grandchild_dir));
                }
                _ => {}
            }
        }
    }
    depths
}

fn core_sources() -> (Vec<Source>, String) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/src");
    let declared = declared_depths(&src);
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut out = Vec::new();
    let mut lib = None;
    for f in files {
        let rel = f
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(&f).unwrap();
        if rel == "lib.rs" {
            lib = Some(text);
            continue;
        }
        let parts: Vec<&str> = rel.split('/').collect();
        let module = parts[0].trim_end_matches(".rs").to_string();
        // depth from the declarations; for an undeclared file, from its place on disk
        let depth = declared.get(&rel).copied().unwrap_or_else(|| {
            let last = parts[parts.len() - 1];
            parts.len() - usize::from(last == "mod.rs")
        });
        let stripped = strip(&text);
        out.push(Source {
            rel,
            module,
            depth,
            text,
            stripped,
        });
    }
    (out, lib.expect("core/src/lib.rs"))
}

/// The layer rule for a reference from module `from` to module `to`; `None` if allowed.
fn rule_broken(from: &str, to: &str) -> Option<String> {
    let (lf, lt) = (layer_of(from)?, layer_of(to)?);
    if from == to || lt < lf {
        return None;
    }
    let name = |l: usize| format!("layer {} ({})", l + 1, LAYERS[l].0);
    if lt > lf {
        Some(format!(
            "{from} ({}) must not import {to} ({}): a layer imports only itself and lower layers",
            name(lf),
            name(lt)
        ))
    } else if ISOLATED.contains(&LAYERS[lf].0) {
        Some(format!(
            "{from} and {to} are both in {}, whose modules must not import each other",
            name(lf)
        ))
    } else {
        None
    }
}

/// All violations in the given sources: `file:line: message` lines.
fn violations(sources: &[Source], lib_stripped: &str) -> Vec<String> {
    let reexports = root_reexports(lib_stripped);
    let mut macros = BTreeMap::new();
    for s in sources {
        for m in exported_macros(&s.stripped) {
            macros.insert(m, s.module.clone());
        }
    }
    let declared = declared_modules(lib_stripped);
    let mut out = Vec::new();
    for s in sources {
        if layer_of(&s.module).is_none() {
            out.push(format!(
                "core/src/{}: module {} is in no layer of host-cli/tests/layers.rs",
                s.rel, s.module
            ));
            continue;
        }
        for r in references(&s.stripped, s.depth) {
            let line = line_of(&s.text, r.offset);
            let target = if declared.contains(&r.name) || layer_of(&r.name).is_some() {
                Some(r.name.clone())
            } else {
                reexports
                    .get(&r.name)
                    .or_else(|| macros.get(&r.name))
                    .cloned()
            };
            let msg = match target {
                None if r.name == "*" => {
                    Some("a glob import of the crate root hides which layers it uses".to_string())
                }
                None if r.name == "self" => None,
                None => Some(format!(
                    "crate::{} is neither a module of a layer nor a re-export of lib.rs",
                    r.name
                )),
                Some(t) if layer_of(&t).is_none() => Some(format!(
                    "crate::{} names module {t}, which is in no layer",
                    r.name
                )),
                Some(t) => rule_broken(&s.module, &t).map(|m| {
                    if t == r.name {
                        m
                    } else {
                        format!("{m} (crate::{} is {t}'s)", r.name)
                    }
                }),
            };
            if let Some(m) = msg {
                out.push(format!("core/src/{}:{line}: {m}", s.rel));
            }
        }
    }
    out
}

#[test]
fn lib_declares_only_modules_placed_in_a_layer() {
    let (sources, lib) = core_sources();
    let declared = declared_modules(&strip(&lib));
    assert!(
        declared.len() >= 10,
        "parsed too few modules from lib.rs: {declared:?}"
    );
    let unplaced: Vec<_> = declared.iter().filter(|m| layer_of(m).is_none()).collect();
    assert!(
        unplaced.is_empty(),
        "core/src/lib.rs declares modules that are in no layer: {unplaced:?}; place each in LAYERS \
         (host-cli/tests/layers.rs) and DESIGN.md"
    );
    for m in &declared {
        assert!(
            sources.iter().any(|s| &s.module == m),
            "module {m} is declared but no file core/src/{m}.rs or core/src/{m}/ was read"
        );
    }
}

#[test]
fn core_layers_point_down() {
    let (sources, lib) = core_sources();
    let lib_stripped = strip(&lib);
    let refs: usize = sources
        .iter()
        .map(|s| references(&s.stripped, s.depth).len())
        .sum();
    assert!(
        refs > 50,
        "found only {refs} crate:: references: is the scanner broken?"
    );
    let v = violations(&sources, &lib_stripped);
    let mut msg = String::new();
    for l in &v {
        writeln!(msg, "  {l}").unwrap();
    }
    assert!(
        v.is_empty(),
        "{} layer violation(s) in core/src (layers, lowest first: {}):\n{msg}",
        v.len(),
        LAYERS
            .iter()
            .enumerate()
            .map(|(i, (n, ms))| format!("{} {n} [{}]", i + 1, ms.join(", ")))
            .collect::<Vec<_>>()
            .join("; ")
    );
}

// ---------------------------------------------------------------------------------------
// The scanner itself.

fn names(src: &str, depth: usize) -> Vec<String> {
    references(&strip(src), depth)
        .into_iter()
        .map(|r| r.name)
        .collect()
}

#[test]
fn scanner_finds_paths_in_uses_groups_and_expressions() {
    assert_eq!(names("use crate::{grid, pen};", 1), ["grid", "pen"]);
    assert_eq!(
        names("use crate::{env::{self, Env}, grid::Config,\n    rng};", 1),
        ["env", "grid", "rng"]
    );
    assert_eq!(names("let n = crate::env::MAX_AGENTS + 1;", 1), ["env"]);
    assert_eq!(names("if x { crate :: \n grid::f() }", 1), ["grid"]);
    assert_eq!(
        names("$crate::systems::AnyEnv::Grid($e) => $body,", 1),
        ["systems"]
    );
    assert_eq!(names("fn f<'a>(x: &'a crate::env::Bounds) {}", 1), ["env"]);
    assert_eq!(
        names("pub(crate) fn f() {} pub(crate) mod m;", 1),
        Vec::<String>::new()
    );
    assert_eq!(names("use crate::*;", 1), ["*"]);
}

#[test]
fn scanner_ignores_comments_and_literals() {
    let none = Vec::<String>::new();
    assert_eq!(names("// use crate::policy;", 1), none);
    assert_eq!(names("//! see [`crate::policy::Versus`]", 1), none);
    assert_eq!(names("/// [`crate::policy::Versus`] wraps it", 1), none);
    assert_eq!(
        names("/* crate::learn /* nested crate::a */ crate::train */", 1),
        none
    );
    assert_eq!(names(r#"let s = "crate::policy \" crate::x";"#, 1), none);
    assert_eq!(
        names(r###"let s = r#"crate::policy " crate::x"#;"###, 1),
        none
    );
    assert_eq!(
        names(r###"let s = r##"a "# crate::x"##; crate::env::Env"###, 1),
        ["env"]
    );
    assert_eq!(names("let s = b\"crate::policy\";", 1), none);
    assert_eq!(names("let q = '\"'; let r = crate::rng::Rng;", 1), ["rng"]);
    assert_eq!(names("let q = '\\''; crate::math::abs(x)", 1), ["math"]);
    assert_eq!(
        names("/* a */ crate::math::abs(x) // crate::policy", 1),
        ["math"]
    );
}

#[test]
fn scanner_resolves_super_chains_that_reach_the_root() {
    // a file two levels down (core/src/pen/env.rs): super::super is the crate root
    assert_eq!(names("use super::super::policy::Versus;", 2), ["policy"]);
    assert_eq!(names("use super::drill::Drill;", 2), Vec::<String>::new());
    // inside an inline module one more super is needed
    assert_eq!(
        names(
            "mod tests { use super::super::x; use super::super::super::{learn, rng}; }",
            2
        ),
        ["learn", "rng"]
    );
    assert_eq!(
        names("mod tests { } use super::super::train;", 2),
        ["train"]
    );
}

#[test]
fn the_rules_flag_upward_and_sideways_imports() {
    let src = |rel: &str, module: &str, depth: usize, text: &str| Source {
        rel: rel.to_string(),
        module: module.to_string(),
        depth,
        text: text.to_string(),
        stripped: strip(text),
    };
    let lib = strip(
        "pub mod env; pub mod grid; pub mod pen; pub mod policy; pub mod systems;\npub use env::{Env, Status as S};\n",
    );
    let sources = [
        src(
            "grid/x.rs",
            "grid",
            2,
            "use crate::pen::Keys;\nuse crate::{env, Env, S};\n",
        ),
        src(
            "env.rs",
            "env",
            1,
            "fn f() { let _ = crate::policy::stream(0, 0); }\n",
        ),
        src(
            "policy/a.rs",
            "policy",
            2,
            "use crate::{grid, pen}; use crate::Unknown;\n",
        ),
        src(
            "systems.rs",
            "systems",
            1,
            "#[macro_export]\nmacro_rules! each_env { () => {} }\n",
        ),
        src("pen/y.rs", "pen", 2, "use crate::each_env;\n"),
        src("extra.rs", "extra", 1, "\n"),
    ];
    let v = violations(&sources, &lib);
    let expect = [
        "core/src/grid/x.rs:1: grid and pen are both in layer 2 (systems)",
        "core/src/env.rs:1: env (layer 1 (foundation)) must not import policy (layer 3 (policy))",
        "core/src/policy/a.rs:1: crate::Unknown is neither",
        "core/src/pen/y.rs:1: pen (layer 2 (systems)) must not import systems (layer 7 (top)): a layer imports only itself and lower layers (crate::each_env is systems's)",
        "core/src/extra.rs: module extra is in no layer",
    ];
    for e in expect {
        assert!(
            v.iter().any(|l| l.starts_with(e)),
            "missing {e:?} in {v:#?}"
        );
    }
    assert_eq!(v.len(), expect.len(), "{v:#?}");
}
