//! The docs' own examples run: every ```` ```toml ```` block of README.md and docs/*.md is a case
//! file that `smallgain check` accepts, unless the line before the block is an HTML comment
//! `<!-- error: TEXT -->`, which marks a deliberate error example: `check` must then reject it
//! (exit 2) with a message containing TEXT. Also: the examples table of docs/case-format.md
//! lists every example in examples/.

use crate::common::*;

/// A TOML block: where it is, its text, and the error it claims (if marked).
struct Block {
    file: String,
    line: usize,
    text: String,
    error: Option<String>,
}

/// The ```` ```toml ```` blocks of one markdown file.
fn blocks(file: &str, md: &str) -> Vec<Block> {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() == "```toml" {
            let error = (0..i)
                .rev()
                .map(|j| lines[j].trim())
                .find(|l| !l.is_empty())
                .and_then(|l| l.strip_prefix("<!-- error:"))
                .and_then(|l| l.strip_suffix("-->"))
                .map(|t| t.trim().to_string());
            let start = i + 1;
            let mut j = start;
            while j < lines.len() && lines[j].trim() != "```" {
                j += 1;
            }
            out.push(Block {
                file: file.to_string(),
                line: start,
                text: lines[start..j].join("\n") + "\n",
                error,
            });
            i = j;
        }
        i += 1;
    }
    out
}

#[test]
fn every_toml_block_in_the_docs_checks() {
    let root = root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let dir = tempfile::tempdir().expect("tmp");
    let mut n = 0;
    for f in &files {
        let md = std::fs::read_to_string(f).expect("markdown");
        let name = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        for b in blocks(&name, &md) {
            n += 1;
            let path = write_case(&dir, &format!("block{n}.toml"), &b.text);
            let o = smallgain(&["check", &path]);
            let (out, err) = (stdout(&o), stderr(&o));
            match &b.error {
                None => assert_eq!(
                    o.status.code(),
                    Some(0),
                    "{}:{}: the block does not check:\n{err}",
                    b.file,
                    b.line
                ),
                Some(claim) => {
                    assert_eq!(
                        o.status.code(),
                        Some(2),
                        "{}:{}: marked `error: {claim}` but check exits {:?}:\n{out}{err}",
                        b.file,
                        b.line,
                        o.status.code()
                    );
                    assert!(
                        err.contains(claim.as_str()),
                        "{}:{}: the error is not the claimed `{claim}`:\n{err}",
                        b.file,
                        b.line
                    );
                }
            }
        }
    }
    assert!(n >= 2, "only {n} TOML block(s) found in the docs");
}

#[test]
fn the_examples_table_lists_every_example() {
    let root = root();
    let md = std::fs::read_to_string(root.join("docs/case-format.md")).expect("case-format.md");
    let table: String = md
        .lines()
        .skip_while(|l| !l.starts_with("| file | what |"))
        .take_while(|l| l.starts_with('|'))
        .collect::<Vec<_>>()
        .join("\n");
    for e in std::fs::read_dir(root.join("examples")).expect("examples/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            assert!(
                table.contains(&format!("`{name}`")),
                "docs/case-format.md's examples table does not list {name}"
            );
        }
    }
}
