//! The Python docstrings have one source, the type stub `python/fivebar/_native.pyi` that
//! IDEs read: this script gives them to the compiled module too, as the macro
//! `pydoc!("Class")`, `pydoc!("Class", member)` or `pydoc!("function")` (a string literal)
//! that the bindings' `#[doc]` attributes use. An item the stub does not document fails to
//! compile.

use std::fmt::Write as _;
use std::path::Path;

const STUB: &str = "python/fivebar/_native.pyi";

/// The stub's documented classes, their methods and properties, and its functions:
/// (key, docstring), the key `Class`, `Class.member` or `function`.
fn docstrings(stub: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = stub.lines().collect();
    let mut out = Vec::new();
    let mut class: Option<String> = None;
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let body = line.trim_start();
        let indent = line.len() - body.len();
        let name = |rest: &str| -> String {
            rest.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        };
        let key = match (
            indent,
            body.strip_prefix("class "),
            body.strip_prefix("def "),
        ) {
            (0, Some(rest), _) => {
                class = Some(name(rest));
                class.clone()
            }
            (0, _, Some(rest)) => {
                class = None;
                Some(name(rest))
            }
            (4, _, Some(rest)) => class.as_ref().map(|c| format!("{c}.{}", name(rest))),
            (0, ..) if !body.is_empty() && !body.starts_with('@') => {
                class = None;
                None
            }
            _ => None,
        };
        i += 1;
        let Some(key) = key else { continue };
        // The header runs to the line where its brackets close; a docstring follows a header
        // that ends in ':' (not in ': ...').
        let mut depth = 0i32;
        let mut header = line;
        loop {
            depth += header.matches(['(', '[']).count() as i32;
            depth -= header.matches([')', ']']).count() as i32;
            if depth <= 0 || i >= lines.len() {
                break;
            }
            header = lines[i];
            i += 1;
        }
        let opens = lines.get(i).map(|l| l.trim_start());
        if !header.trim_end().ends_with(':') || !opens.is_some_and(|l| l.starts_with("\"\"\"")) {
            continue;
        }
        let mut text = String::new();
        let mut rest = &opens.unwrap_or_default()[3..];
        loop {
            if let Some(end) = rest.find("\"\"\"") {
                text.push_str(&rest[..end]);
                break;
            }
            text.push_str(rest);
            text.push('\n');
            i += 1;
            match lines.get(i) {
                Some(l) => rest = l,
                None => break,
            }
        }
        i += 1;
        out.push((key, clean(&text)));
    }
    out
}

/// Python's `inspect.cleandoc`: the first line stripped, the others dedented by their common
/// indentation, blank lines at either end dropped.
fn clean(text: &str) -> String {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or("").trim().to_string();
    let rest: Vec<&str> = lines.collect();
    let indent = rest
        .iter()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .min()
        .unwrap_or(0);
    let mut all = vec![first];
    all.extend(
        rest.iter()
            .map(|l| l.get(indent..).unwrap_or("").trim_end().to_string()),
    );
    all.join("\n").trim_matches('\n').to_string()
}

fn main() {
    // Beside the manifest in the repository; at the top of a source distribution, where
    // maturin puts the Python sources next to pyproject.toml.
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let path = Path::new(&manifest)
        .ancestors()
        .map(|dir| dir.join(STUB))
        .find(|p| p.exists())
        .expect("the type stub python/fivebar/_native.pyi");
    println!("cargo:rerun-if-changed={}", path.display());
    let stub = std::fs::read_to_string(&path).expect("the type stub is readable");
    let mut arms = String::new();
    for (key, doc) in docstrings(&stub) {
        let mut patterns = vec![match key.split_once('.') {
            Some((class, member)) => format!("{class:?}, {member}"),
            None => format!("{key:?}"),
        }];
        // A class or a function by its name as an identifier too (the exception classes).
        if !key.contains('.') {
            patterns.push(key.clone());
        }
        for pattern in patterns {
            writeln!(arms, "    ({pattern}) => {{ {doc:?} }};").expect("a String takes writes");
        }
    }
    let code = format!(
        "/// The docstring of a stub item: `pydoc!(\"Class\")` (or `pydoc!(Class)`), \
         `pydoc!(\"Class\", member)`, `pydoc!(\"function\")`.\nmacro_rules! pydoc {{\n{arms}}}\n"
    );
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("pydoc.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}
