//! `cargo xtask links`: every relative link of the project's Markdown (the README, ARCHITECTURE,
//! CHANGELOG, `docs/` and its tutorials) names a file that exists, and a `#fragment` names one of
//! that page's headings (their GitHub and mdBook anchors: lower case, spaces to hyphens,
//! punctuation dropped). A link from a book page (under `docs/`) may not leave `docs/`: the book
//! would not hold its target. Links to the web (`http:`, `https:`, `mailto:`) are not fetched.

use std::path::{Component, Path, PathBuf};

use anyhow::Context;

/// One broken link: the page, its 1-based line, the link and what is wrong.
#[derive(Debug, PartialEq)]
pub struct Broken {
    /// The page holding the link, relative to the root.
    pub page: PathBuf,
    /// The link's line.
    pub line: usize,
    /// The link as written.
    pub link: String,
    /// Why it is broken.
    pub why: String,
}

/// The anchor a heading gets: lower case, spaces to hyphens, only letters, digits, `-` and `_`.
pub fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a page's headings (`#` lines outside code blocks).
fn anchors(text: &str) -> Vec<String> {
    let mut fenced = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            out.push(anchor(line.trim_start_matches('#')));
        }
    }
    out
}

/// The link targets of a page's inline links `[text](target)` outside code, with their lines.
pub fn links(text: &str) -> Vec<(usize, String)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Inline code spans are not links.
        let plain: String = line
            .split('`')
            .enumerate()
            .map(|(i, s)| if i % 2 == 0 { s } else { "" })
            .collect();
        let mut rest = plain.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            let target = after[..end].split_whitespace().next().unwrap_or("");
            out.push((k + 1, target.to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// `path` with `.` and `..` resolved, without touching the filesystem.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// How many links one page (`page` relative to `root`) has, and the broken ones.
pub fn check_page(root: &Path, page: &Path) -> anyhow::Result<(usize, Vec<Broken>)> {
    let text = std::fs::read_to_string(root.join(page))
        .with_context(|| format!("reading {}", page.display()))?;
    let in_book = page.starts_with("docs");
    let all = links(&text);
    let count = all.len();
    let mut broken = Vec::new();
    for (line, link) in all {
        if link.is_empty()
            || ["http:", "https:", "mailto:"]
                .iter()
                .any(|s| link.starts_with(s))
        {
            continue;
        }
        let (file, fragment) = link.split_once('#').unwrap_or((&link, ""));
        let target = if file.is_empty() {
            page.to_path_buf()
        } else {
            normalise(&page.parent().unwrap_or(Path::new("")).join(file))
        };
        let why = if target.starts_with("..") || target.as_os_str().is_empty() {
            Some("leaves the repository".to_string())
        } else if in_book && !target.starts_with("docs") {
            Some("leaves docs/, so the book does not hold it".to_string())
        } else if !root.join(&target).exists() {
            Some(format!("{} does not exist", target.display()))
        } else if !fragment.is_empty() && target.extension().is_some_and(|e| e == "md") {
            let page_text = std::fs::read_to_string(root.join(&target))?;
            (!anchors(&page_text).iter().any(|a| a == fragment))
                .then(|| format!("{} has no heading #{fragment}", target.display()))
        } else {
            None
        };
        if let Some(why) = why {
            broken.push(Broken {
                page: page.to_path_buf(),
                line,
                link,
                why,
            });
        }
    }
    Ok((count, broken))
}

/// The pages checked: the root's Markdown and every page under `docs/`.
fn pages(root: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = ["README.md", "ARCHITECTURE.md", "CHANGELOG.md"]
        .iter()
        .map(PathBuf::from)
        .filter(|p| root.join(p).exists())
        .collect();
    let mut dirs = vec![PathBuf::from("docs")];
    while let Some(dir) = dirs.pop() {
        let mut entries: Vec<_> = std::fs::read_dir(root.join(&dir))
            .with_context(|| format!("reading {}", dir.display()))?
            .collect::<Result<_, _>>()?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let rel = dir.join(e.file_name());
            if e.file_type()?.is_dir() {
                dirs.push(rel);
            } else if rel.extension().is_some_and(|x| x == "md") {
                out.push(rel);
            }
        }
    }
    Ok(out)
}

/// `cargo xtask links`.
pub fn run(root: &Path) -> anyhow::Result<bool> {
    let pages = pages(root)?;
    let mut broken = Vec::new();
    let mut count = 0;
    for page in &pages {
        let (n, b) = check_page(root, page)?;
        count += n;
        broken.extend(b);
    }
    for b in &broken {
        println!("{}:{}: ({}) {}", b.page.display(), b.line, b.link, b.why);
    }
    println!(
        "links: {} links in {} pages, {} broken",
        count,
        pages.len(),
        broken.len()
    );
    Ok(broken.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchors_follow_the_heading_rule() {
        assert_eq!(anchor(" In orbit: the outcome"), "in-orbit-the-outcome");
        assert_eq!(
            anchor("What `check` says (eq. 57)"),
            "what-check-says-eq-57"
        );
    }

    #[test]
    fn links_outside_code_are_found_with_their_lines() {
        let text = "a [x](a.md) and `[y](no.md)`\n```\n[z](no.md)\n```\n[w](b.md#c \"t\")";
        assert_eq!(
            links(text),
            vec![(1, "a.md".to_string()), (5, "b.md#c".to_string())]
        );
    }

    #[test]
    fn broken_files_fragments_and_escapes_are_named() {
        let root = std::env::temp_dir().join(format!("xtask-links-{}", std::process::id()));
        std::fs::create_dir_all(root.join("docs")).unwrap();
        std::fs::write(root.join("docs/a.md"), "# A page\n## Its part\n").unwrap();
        std::fs::write(root.join("ARCHITECTURE.md"), "").unwrap();
        std::fs::write(
            root.join("docs/b.md"),
            "[ok](a.md#its-part) [gone](c.md) [frag](a.md#nope) [out](../ARCHITECTURE.md) \
             [web](https://x.org/y.md)\n",
        )
        .unwrap();
        let (count, broken) = check_page(&root, Path::new("docs/b.md")).unwrap();
        assert_eq!(count, 5);
        let whys: Vec<_> = broken.iter().map(|b| b.link.as_str()).collect();
        assert_eq!(whys, ["c.md", "a.md#nope", "../ARCHITECTURE.md"]);
        assert!(broken[1].why.contains("no heading #nope"));
        assert!(broken[2].why.contains("leaves docs/"));
        std::fs::remove_dir_all(&root).unwrap();
    }
}
