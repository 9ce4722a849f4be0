//! Every relative link and image in README.md, BENCHMARKS.md and docs/*.md
//! points at a file that exists in the repository.
//!
//! A link is `[text](target)` or `![alt](target)` outside fenced code blocks
//! and inline code spans. Targets starting with `http://`, `https://` or
//! `mailto:` are skipped; the rest must resolve, relative to the page that
//! holds it, to an existing file, and a `#fragment` into a Markdown page
//! (or a pure `#anchor` into its own page) to one of that page's headings.

use std::path::{Path, PathBuf};

/// The pages whose links are checked: README.md, BENCHMARKS.md, docs/*.md.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut pages = vec![root.join("README.md"), root.join("BENCHMARKS.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|entry| entry.expect("readable docs/ entry").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// The line with its inline code spans (`...`) removed.
fn without_code_spans(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// Link targets of one line (outside code spans), in order.
fn link_targets(line: &str) -> Vec<String> {
    let text = without_code_spans(line);
    let mut targets = Vec::new();
    let mut rest = text.as_str();
    while let Some(at) = rest.find("](") {
        let before = &rest[..at];
        let after = &rest[at + 2..];
        rest = after;
        if !before.contains('[') {
            continue;
        }
        let Some(end) = after.find(')') else { break };
        // `[text](target "title")`: the target is the first word.
        let target = after[..end].split_whitespace().next().unwrap_or("");
        targets.push(target.trim_matches(|c| c == '<' || c == '>').to_string());
        rest = &after[end + 1..];
    }
    targets
}

/// (line number, target) of every link of a Markdown text, fenced code
/// blocks skipped.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_fence = false;
    for (number, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            continue;
        }
        for target in link_targets(line) {
            out.push((number + 1, target));
        }
    }
    out
}

fn is_external(target: &str) -> bool {
    ["http://", "https://", "mailto:"]
        .iter()
        .any(|scheme| target.starts_with(scheme))
}

/// The anchor GitHub gives a heading's text: lower case, every character
/// that is not a letter, a digit, a space, `-` or `_` dropped, spaces made
/// `-` (a repeated heading's anchor gets `-1`, `-2`, … in [`anchors`]).
fn slug(heading: &str) -> String {
    without_code_spans_kept(heading)
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// A heading's text with its code spans' backticks dropped (their text
/// stays in the anchor).
fn without_code_spans_kept(line: &str) -> String {
    line.replace('`', "")
}

/// The anchors of every heading (`#` to `######`) of a Markdown text,
/// fenced code blocks skipped.
fn anchors(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut in_fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if in_fence || !(1..=6).contains(&hashes) || !line[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(line[hashes..].trim());
        let repeats = out
            .iter()
            .filter(|a| {
                **a == base
                    || a.strip_prefix(&format!("{base}-"))
                        .is_some_and(|n| n.parse::<u32>().is_ok())
            })
            .count();
        out.push(if repeats == 0 {
            base
        } else {
            format!("{base}-{repeats}")
        });
    }
    out
}

#[test]
fn heading_anchors_follow_github() {
    let text = "# The event engine\n## `normal-only` is refused\n### The floor at φ = 0.1\n```\n# not a heading\n```\n## Cost\n## Cost\n#hashtag\n";
    assert_eq!(
        anchors(text),
        [
            "the-event-engine",
            "normal-only-is-refused",
            "the-floor-at-φ--01",
            "cost",
            "cost-1"
        ]
    );
}

#[test]
fn link_parsing_finds_links_and_images_and_skips_code() {
    let text = "See [a](docs/a.md#x) and ![b](b.svg).\n`[c](not-a-link)`\n```\n[d](in-fence)\n```\n[e](<f.md> \"title\") [g](#h)\n";
    let found: Vec<String> = links(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(found, ["docs/a.md#x", "b.svg", "f.md", "#h"]);
}

#[test]
fn every_relative_link_in_the_documents_resolves_to_a_committed_file_and_heading() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    let mut broken = Vec::new();
    for page in pages(root) {
        let text =
            std::fs::read_to_string(&page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
        let folder = page.parent().expect("a page has a folder");
        for (line, target) in links(&text) {
            if target.is_empty() || is_external(&target) {
                continue;
            }
            let (path, fragment) = match target.split_once('#') {
                Some((path, fragment)) => (path, Some(fragment)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                page.clone()
            } else {
                folder.join(path)
            };
            checked += 1;
            let fine = file.is_file()
                && match fragment {
                    Some(fragment) if file.extension().is_some_and(|e| e == "md") => {
                        let linked = std::fs::read_to_string(&file).unwrap_or_default();
                        anchors(&linked).iter().any(|a| a == fragment)
                    }
                    _ => true,
                };
            if !fine {
                broken.push(format!(
                    "{}:{line}: {target}",
                    page.strip_prefix(root).unwrap_or(&page).display()
                ));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    // The pages link each other and their figures; far fewer checked links
    // would mean the parser stopped seeing them.
    assert!(checked >= 40, "only {checked} relative links checked");
}
