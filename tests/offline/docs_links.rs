//! The README and the pages under `docs/` link only to files that exist
//! inside the repository: every relative markdown link or image target
//! `](target)` resolves to a file under the crate root. Absolute URLs
//! (`scheme://...`), `mailto:` links and pure `#anchors` are not checked;
//! a `#fragment` after a path is ignored. Links inside code (fenced blocks
//! and inline code spans) are not links and are skipped.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .expect("the crate root exists")
}

/// README.md and every `*.md` under `docs/`, recursively, in a stable order.
fn markdown_files(root: &Path) -> Vec<PathBuf> {
    let mut files = vec![root.join("README.md")];
    let mut dirs = vec![root.join("docs")];
    let mut found = Vec::new();
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                found.push(path);
            }
        }
    }
    found.sort();
    files.extend(found);
    files
}

/// Removes inline code spans (`` `...` ``, any number of backticks) from one line.
fn strip_code_spans(line: &str) -> String {
    let b = line.as_bytes();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'`' {
            let mut n = 0;
            while i + n < b.len() && b[i + n] == b'`' {
                n += 1;
            }
            let fence = &line[i..i + n];
            // The span ends at the next run of exactly the same backticks.
            let mut j = i + n;
            let mut end = None;
            while let Some(k) = line[j..].find(fence) {
                let at = j + k;
                let after = at + n;
                if after >= b.len() || b[after] != b'`' {
                    end = Some(after);
                    break;
                }
                j = after;
                while j < b.len() && b[j] == b'`' {
                    j += 1;
                }
            }
            match end {
                Some(e) => {
                    out.push(' ');
                    i = e;
                }
                None => {
                    out.push_str(fence);
                    i += n;
                }
            }
        } else {
            let ch = line[i..].chars().next().expect("inside the line");
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// Every `](target)` of a markdown text, with its 1-based line number,
/// outside fenced code blocks and inline code. The target is the text up
/// to the matching `)` (balanced parentheses), without a `"title"` and
/// without `<...>` brackets.
fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fence: Option<&str> = None;
    for (k, raw) in text.lines().enumerate() {
        let trimmed = raw.trim_start();
        if let Some(f) = fence {
            if trimmed.starts_with(f) {
                fence = None;
            }
            continue;
        }
        if trimmed.starts_with("```") {
            fence = Some("```");
            continue;
        }
        if trimmed.starts_with("~~~") {
            fence = Some("~~~");
            continue;
        }
        let line = strip_code_spans(raw);
        let mut rest = line.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let mut depth = 0usize;
            let mut end = None;
            for (i, c) in after.char_indices() {
                match c {
                    '(' => depth += 1,
                    ')' if depth == 0 => {
                        end = Some(i);
                        break;
                    }
                    ')' => depth -= 1,
                    _ => {}
                }
            }
            let Some(end) = end else { break };
            let mut target = after[..end].trim();
            // `](path "title")`: the target is the part before the title.
            if let Some(sp) = target.find(char::is_whitespace) {
                if target.starts_with('<') {
                    if let Some(close) = target.find('>') {
                        target = &target[..=close];
                    }
                } else {
                    target = &target[..sp];
                }
            }
            let target = target.trim_start_matches('<').trim_end_matches('>');
            out.push((k + 1, target.to_string()));
            rest = &after[end + 1..];
        }
    }
    out
}

/// Whether a target points outside the file tree and is not checked here.
fn is_external(target: &str) -> bool {
    let scheme = target.find("://").is_some_and(|i| {
        i > 0
            && target[..i]
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+.-".contains(c))
    });
    scheme || target.starts_with("mailto:") || target.starts_with('#')
}

/// Why a relative link target is broken, or `None` when it resolves to a
/// file inside `root`.
fn broken(root: &Path, md: &Path, target: &str) -> Option<String> {
    let path = target.split('#').next().unwrap_or_default();
    if path.is_empty() {
        return Some("empty link target".into());
    }
    let base = if path.starts_with('/') {
        root.join(path.trim_start_matches('/'))
    } else {
        md.parent().unwrap_or(root).join(path)
    };
    let Ok(resolved) = base.canonicalize() else {
        return Some(format!("{} does not exist", base.display()));
    };
    if !resolved.starts_with(root) {
        return Some(format!("{} is outside the repository", resolved.display()));
    }
    if !resolved.is_file() {
        return Some(format!("{} is not a file", resolved.display()));
    }
    None
}

#[test]
fn every_relative_link_in_the_readme_and_docs_resolves_to_a_file_in_the_repository() {
    let root = root();
    let mut problems = Vec::new();
    let mut checked = 0usize;
    let mut readme_links = 0usize;
    for md in markdown_files(&root) {
        let text =
            std::fs::read_to_string(&md).unwrap_or_else(|e| panic!("{}: cannot read: {e}", md.display()));
        let shown = md.strip_prefix(&root).unwrap_or(&md).display().to_string();
        for (line, target) in link_targets(&text) {
            if shown == "README.md" {
                readme_links += 1;
            }
            if is_external(&target) {
                continue;
            }
            checked += 1;
            if let Some(why) = broken(&root, &md, &target) {
                problems.push(format!("{shown}:{line}: ]({target}): {why}"));
            }
        }
    }
    assert!(
        readme_links > 0,
        "found no markdown link in README.md: the link check would pass on nothing"
    );
    assert!(
        problems.is_empty(),
        "{} of {checked} relative links are broken:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
}

#[test]
fn link_extraction_skips_code_and_reads_titles_brackets_and_nested_parentheses() {
    let text = "\
See [a](docs/a.md#part) and ![b](<docs/b c.svg> \"B\") and [c](c_(1).md \"t\").
Inline `[x](not-a-link.md)` and ``[y](`also-not`.md)`` are code.
```sh
echo [z](in-a-fence.md)
```
[web](https://example.com/x) [mail](mailto:a@b.c) [here](#anchor)
";
    let got: Vec<(usize, String)> = link_targets(text);
    let want: Vec<(usize, String)> = vec![
        (1, "docs/a.md#part".into()),
        (1, "docs/b c.svg".into()),
        (1, "c_(1).md".into()),
        (6, "https://example.com/x".into()),
        (6, "mailto:a@b.c".into()),
        (6, "#anchor".into()),
    ];
    assert_eq!(got, want);
    let external: Vec<bool> = got.iter().map(|(_, t)| is_external(t)).collect();
    assert_eq!(external, [false, false, false, true, true, true]);
}
