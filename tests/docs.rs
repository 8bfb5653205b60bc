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

/// A `<!-- figures: ARGS => FIG FIG … -->` comment: the figures the paragraph after it quotes,
/// and the command that prints them.
struct Figures {
    file: String,
    line: usize,
    args: Vec<String>,
    figures: Vec<String>,
    /// The paragraph the comment heads (up to the next blank line).
    paragraph: String,
}

/// The figures comments of one markdown file, and the paragraphs of its prose (outside code
/// blocks) with the line each starts on.
fn figures(file: &str, md: &str) -> (Vec<Figures>, Vec<(usize, String)>) {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let mut paragraphs = Vec::new();
    let (mut in_code, mut start, mut cur) = (false, 0, String::new());
    for (i, l) in lines.iter().enumerate() {
        if l.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        if let Some(body) = l
            .trim()
            .strip_prefix("<!-- figures:")
            .and_then(|b| b.strip_suffix("-->"))
        {
            let (args, figs) = body.split_once("=>").unwrap_or_else(|| {
                panic!(
                    "{file}:{}: expected `<!-- figures: ARGS => FIG … -->`",
                    i + 1
                )
            });
            let paragraph = lines[i + 1..]
                .iter()
                .take_while(|l| !l.trim().is_empty())
                .copied()
                .collect::<Vec<_>>()
                .join("\n");
            out.push(Figures {
                file: file.to_string(),
                line: i + 1,
                args: args.split_whitespace().map(str::to_string).collect(),
                figures: figs.split_whitespace().map(str::to_string).collect(),
                paragraph,
            });
            continue;
        }
        if l.trim().is_empty() {
            if !cur.is_empty() {
                paragraphs.push((start, std::mem::take(&mut cur)));
            }
        } else {
            if cur.is_empty() {
                start = i + 1;
            }
            cur.push_str(l);
            cur.push('\n');
        }
    }
    if !cur.is_empty() {
        paragraphs.push((start, cur));
    }
    (out, paragraphs)
}

/// Whether `fig` occurs in `text` as a whole number (not inside a longer one).
fn has_figure(text: &str, fig: &str) -> bool {
    let part = |c: char| c.is_ascii_digit() || c == '.' || c == 'e' || c == '-';
    text.match_indices(fig).any(|(at, _)| {
        let before = text[..at].chars().next_back();
        let after = text[at + fig.len()..].chars().next();
        // A trailing `.` ends a sentence; `e-` continues a number only with a digit after.
        let after_ok = match after {
            None => true,
            Some('.') => !text[at + fig.len() + 1..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit()),
            Some(c) => !part(c),
        };
        before.is_none_or(|c| !(c.is_ascii_digit() || c == '.')) && after_ok
    })
}

/// The numbers prose quotes as results: scientific notation (`4.36e-100`) and decimals with
/// three or more digits after the point (`0.999953`).
fn quoted_numbers(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_digit() && (i == 0 || !chars[i - 1].is_ascii_alphanumeric());
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && chars[j].is_ascii_digit() {
            j += 1;
        }
        let mut decimals = 0;
        if j + 1 < chars.len() && chars[j] == '.' && chars[j + 1].is_ascii_digit() {
            j += 1;
            while j < chars.len() && chars[j].is_ascii_digit() {
                j += 1;
                decimals += 1;
            }
        }
        let mut sci = false;
        if decimals > 0 && j + 1 < chars.len() && chars[j] == 'e' {
            let mut k = j + 1;
            if k < chars.len() && (chars[k] == '-' || chars[k] == '+') {
                k += 1;
            }
            if k < chars.len() && chars[k].is_ascii_digit() {
                while k < chars.len() && chars[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
                sci = true;
            }
        }
        if sci || decimals >= 3 {
            out.push(chars[i..j].iter().collect());
        }
        i = j.max(i + 1);
    }
    out
}

/// Runs one figures comment's command: `run` writes to a fresh directory, in process. Its
/// stdout and stderr, and for `run` the report.md it wrote.
/// `file PATH`: the figures are computed (and asserted) by the test or source at PATH: its text.
fn produce(args: &[String], tmp: &std::path::Path, n: usize) -> String {
    if let [kind, path] = args {
        if kind == "file" {
            return std::fs::read_to_string(root().join(path)).expect("the file a figure names");
        }
    }
    let mut a: Vec<String> = args.to_vec();
    if a.first().is_some_and(|c| c == "run") {
        let out = tmp.join(format!("out{n}"));
        a.extend([
            "--in-process".into(),
            "--out".into(),
            out.display().to_string(),
        ]);
    }
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    let o = smallgain(&refs);
    let mut text = stdout(&o) + &stderr(&o);
    if let Ok(md) = std::fs::read_to_string(tmp.join(format!("out{n}/report.md"))) {
        text.push_str(&md);
    }
    text
}

/// Every result figure README.md and docs/*.md quote in prose (scientific notation, or three or
/// more decimals; outside code blocks and inline code spans) sits in a paragraph headed by a `<!-- figures: ARGS => FIG … -->` comment
/// that lists it, and `smallgain ARGS` prints it today: a figure cannot go stale.
#[test]
fn every_quoted_figure_is_what_the_tool_prints() {
    let root = root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let tmp = tempfile::tempdir().expect("tmp");
    let mut checked = 0;
    for f in &files {
        let md = std::fs::read_to_string(f).expect("markdown");
        let name = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        let (blocks, paragraphs) = figures(&name, &md);
        for (line, p) in &paragraphs {
            // Inline code spans (`…`) show syntax and schema shapes, not results.
            let prose: String = p
                .split('`')
                .enumerate()
                .filter(|(k, _)| k % 2 == 0)
                .map(|(_, t)| t)
                .collect::<Vec<_>>()
                .join(" ");
            for q in quoted_numbers(&prose) {
                let covered = blocks
                    .iter()
                    .any(|b| b.paragraph.contains(p.trim_end()) && b.figures.contains(&q));
                assert!(
                    covered,
                    "{name}:{line}: the figure {q} is quoted without a `<!-- figures: ARGS => \
                     {q} -->` comment heading its paragraph (the command that prints it)"
                );
            }
        }
        for b in &blocks {
            let out = produce(&b.args, tmp.path(), checked);
            for fig in &b.figures {
                assert!(
                    has_figure(&b.paragraph, fig),
                    "{}:{}: {fig} is listed but not quoted in the paragraph",
                    b.file,
                    b.line
                );
                assert!(
                    has_figure(&out, fig),
                    "{}:{}: `smallgain {}` does not print {fig}:\n{out}",
                    b.file,
                    b.line,
                    b.args.join(" ")
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} figures comment(s) found");
}

#[test]
fn quoted_numbers_are_found_and_matched_whole() {
    assert_eq!(
        quoted_numbers("P ≥ 0.999953, 4.65e-8 per room; degree 10, 2.4 s, 1e-30, x1.25"),
        ["0.999953", "4.65e-8"]
    );
    assert!(has_figure("bound 4.36e-100.", "4.36e-100"));
    assert!(!has_figure("bound 4.365e-100", "4.36e-100"));
    assert!(!has_figure("0.9999532", "0.999953"));
    assert!(!has_figure("10.999953", "0.999953"));
}
