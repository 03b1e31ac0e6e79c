//! A topic is declared once (`src/topics.rs`): no other non-test source of the workspace
//! spells a topic name in a string literal — it takes the name from `Topic::name`, so a
//! renamed or added topic cannot leave a stale copy behind.

use padnav_messages::Topic;
use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() {
            // build output, tests, benchmarks and examples are not the product's code
            if !matches!(name, "target" | "tests" | "benches" | "examples" | ".git") {
                sources(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

/// The part of a line inside string literals (escapes skipped), comments dropped.
fn literal_text(line: &str) -> String {
    let mut out = String::new();
    let mut in_str = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if !in_str && c == '/' && chars.peek() == Some(&'/') {
            break;
        }
        if in_str && c == '\\' {
            chars.next();
            continue;
        }
        if c == '"' {
            in_str = !in_str;
            out.push(' ');
            continue;
        }
        if in_str {
            out.push(c);
        }
    }
    out
}

#[test]
fn no_topic_name_is_spelled_outside_its_declaration() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    sources(&root, &mut files);
    assert!(
        files.len() > 50,
        "found only {} sources under {}",
        files.len(),
        root.display()
    );
    let mut found = Vec::new();
    for f in &files {
        if f.ends_with("shared/messages/src/topics.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        // a file's unit tests are test code
        let product = text.split("#[cfg(test)]").next().unwrap_or("");
        for (i, line) in product.lines().enumerate() {
            let lit = literal_text(line);
            for t in Topic::ALL {
                if lit.contains(t.name()) {
                    found.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "topic names spelled outside shared/messages/src/topics.rs (use Topic::name):\n{}",
        found.join("\n")
    );
}
