//! The architecture's promises, checked: docs/ARCHITECTURE.md names files that exist, no
//! `worker/*` or `protocol/` crate depends on a `coordinator/*` crate (from `cargo metadata`),
//! and no source file or function outgrows the limits of the developers' guide.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Most lines of a source file outside tests.
const MAX_FILE_LINES: usize = 800;
/// Most lines of a function outside test modules.
const MAX_FN_LINES: usize = 150;

fn root() -> PathBuf {
    // The test target belongs to the binary's package, coordinator/cli.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("workspace root")
}

/// Every backticked path in the document that starts with a top-level folder of the repo.
fn named_paths(doc: &str) -> Vec<String> {
    const TOP: [&str; 7] = [
        "worker/",
        "coordinator/",
        "protocol/",
        "tests/",
        "deploy/",
        "docs/",
        "examples/",
    ];
    doc.split('`')
        .skip(1)
        .step_by(2)
        .filter(|s| TOP.iter().any(|t| s.starts_with(t)) && !s.contains(' ') && !s.contains('*'))
        .map(str::to_string)
        .collect()
}

#[test]
fn architecture_doc_names_files_that_exist() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).expect("doc");
    let paths = named_paths(&doc);
    assert!(
        paths.len() > 40,
        "the paper-to-file table is there: {paths:?}"
    );
    let missing: Vec<&String> = paths.iter().filter(|p| !root().join(p).exists()).collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names missing paths: {missing:?}"
    );
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README");
    assert!(
        readme.contains("docs/ARCHITECTURE.md"),
        "the README points to it"
    );
}

/// `cargo metadata` of the workspace (no dependencies' own packages).
fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("metadata is JSON")
}

/// `(package name, its directory relative to the root, local dependencies' directories)`.
fn local_graph() -> Vec<(String, String, Vec<String>)> {
    let meta = metadata();
    let root = root();
    let rel = |p: &str| {
        Path::new(p)
            .strip_prefix(&root)
            .map(|r| r.to_string_lossy().into_owned())
            .unwrap_or_else(|_| p.to_string())
    };
    let packages = meta["packages"].as_array().expect("packages");
    packages
        .iter()
        .map(|p| {
            let manifest = p["manifest_path"].as_str().expect("manifest path");
            let dir = rel(Path::new(manifest)
                .parent()
                .expect("dir")
                .to_str()
                .expect("utf-8"));
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter_map(|d| d["path"].as_str().map(rel))
                .collect();
            (p["name"].as_str().expect("name").to_string(), dir, deps)
        })
        .collect()
}

#[test]
fn dependencies_point_one_way() {
    let graph = local_graph();
    assert!(
        graph.len() >= 12,
        "every workspace crate is listed: {graph:?}"
    );
    for (name, dir, deps) in &graph {
        let lower = dir.starts_with("worker") || dir.starts_with("protocol");
        for d in deps {
            assert!(
                !(lower && d.starts_with("coordinator")),
                "{name} ({dir}) depends on {d}: worker/* and protocol/ never depend on coordinator/*"
            );
            assert!(
                dir != "protocol",
                "protocol depends on {d}: it depends on no other smallgain crate"
            );
        }
    }
    // The layering inside worker/: polynomials know nothing of SOS, SOS nothing of barriers.
    let deps_of = |n: &str| {
        graph
            .iter()
            .find(|(name, ..)| name == n)
            .map(|(_, _, d)| d.clone())
            .unwrap_or_else(|| panic!("{n} is a workspace crate"))
    };
    assert!(deps_of("smallgain-poly").is_empty());
    assert!(!deps_of("smallgain-sos")
        .iter()
        .any(|d| d.contains("barrier")));
    assert!(!deps_of("smallgain-barrier")
        .iter()
        .any(|d| d == "worker" || d.contains("protocol")));
}

/// The command line's syntax stays in the binary: only `coordinator/cli` depends on clap, and
/// no source file of another crate (libraries, the Python extension) names it. The library
/// takes typed options (`coordinator/src/options.rs`).
#[test]
fn only_the_binary_knows_clap() {
    let meta = metadata();
    let mut users: Vec<String> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter(|p| {
            (p["dependencies"].as_array().expect("dependencies"))
                .iter()
                .any(|d| d["name"] == "clap" && d["kind"].is_null())
        })
        .map(|p| p["name"].as_str().expect("name").to_string())
        .collect();
    users.sort();
    assert_eq!(users, ["smallgain"], "packages that depend on clap");
    let binary = root().join("coordinator/cli/src");
    let mut files = Vec::new();
    for top in ["worker", "coordinator", "protocol", "python/src"] {
        sources(&root().join(top), &mut files);
    }
    assert!(
        files.iter().any(|f| f.starts_with(&binary)),
        "the binary's files are scanned"
    );
    let offenders: Vec<String> = files
        .iter()
        .filter(|f| !f.starts_with(&binary))
        .filter(|f| names_clap(&std::fs::read_to_string(f).expect("readable")))
        .map(|f| f.strip_prefix(root()).unwrap_or(f).display().to_string())
        .collect();
    assert!(
        offenders.is_empty(),
        "files outside coordinator/cli/src that use clap: {offenders:?}"
    );
}

/// Whether Rust source `text` uses clap (a path, an import, or a derive of it).
fn names_clap(text: &str) -> bool {
    ["clap::", "use clap", "extern crate clap"]
        .iter()
        .any(|p| text.contains(p))
}

#[test]
fn the_clap_scanner_sees_imports_and_derives() {
    assert!(names_clap("use clap::Parser;"));
    assert!(names_clap("#[derive(clap::ValueEnum, Clone)]"));
    assert!(names_clap("use clap as c;"));
    assert!(!names_clap(
        "// the binary parses flags\nuse std::path::Path;"
    ));
}

/// Source files of the libraries and the binary (not tests, not benches).
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable").flatten() {
        let p = entry.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() {
            if !matches!(name, "target" | "tests" | "benches" | ".git") {
                sources(&p, out);
            }
        } else if name.ends_with(".rs") && name != "tests.rs" {
            out.push(p);
        }
    }
}

/// `(first line, length)` of every function before the file's `#[cfg(test)]` section, found by
/// rustfmt's layout: a `fn` line and the closing brace at the same indentation.
fn long_functions(text: &str) -> Vec<(usize, usize, String)> {
    let lines: Vec<&str> = text.lines().take_while(|l| *l != "#[cfg(test)]").collect();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        let head = t
            .trim_start_matches("pub(crate) ")
            .trim_start_matches("pub(super) ")
            .trim_start_matches("pub ")
            .trim_start_matches("const ")
            .trim_start_matches("unsafe ");
        if !head.starts_with("fn ") || t.ends_with(';') {
            continue;
        }
        let close = format!("{}}}", " ".repeat(indent));
        if let Some(len) = lines[i..].iter().position(|l| *l == close) {
            if len + 1 > MAX_FN_LINES {
                found.push((i + 1, len + 1, head.chars().take(60).collect()));
            }
        }
    }
    found
}

#[test]
fn no_source_file_or_function_outgrows_the_limits() {
    let mut files = Vec::new();
    for top in ["worker", "coordinator", "protocol"] {
        sources(&root().join(top), &mut files);
    }
    assert!(files.len() > 50, "sources found: {}", files.len());
    let mut problems = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).expect("readable");
        let name = f.strip_prefix(root()).unwrap_or(f).display().to_string();
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            problems.push(format!("{name}: {n} lines"));
        }
        for (line, len, head) in long_functions(&text) {
            problems.push(format!("{name}:{line}: `{head}` is {len} lines"));
        }
    }
    assert!(
        problems.is_empty(),
        "over the limits:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_function_scanner_measures_rustfmt_layout() {
    let body = "    x += 1;\n".repeat(MAX_FN_LINES);
    let text = format!(
        "fn short() {{\n}}\n\npub fn long() {{\n{body}}}\n\n#[cfg(test)]\nfn t() {{\n{body}}}\n"
    );
    let found = long_functions(&text);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].0, 4);
    assert_eq!(found[0].1, MAX_FN_LINES + 2);
}

#[test]
fn nothing_that_crosses_the_wire_skips_fields_conditionally() {
    // Jobs and results (worker/*, protocol/) are bincode, which is not self-describing: a field
    // skipped on one side only shifts every later field. JSON-only types live in coordinator/.
    let mut files = Vec::new();
    for top in ["worker", "protocol"] {
        sources(&root().join(top), &mut files);
    }
    let offenders: Vec<String> = files
        .iter()
        .filter(|f| {
            std::fs::read_to_string(f)
                .map(|t| t.contains(concat!("skip_serializing", "_if")))
                .unwrap_or(false)
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        offenders.is_empty(),
        "conditional skips on wire types: {offenders:?}"
    );
}

/// Whether `text` uses the identifier `name` (not as part of a longer identifier).
fn names_identifier(text: &str, name: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(name).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + name.len()..].chars().next();
        !before.is_some_and(ident) && !after.is_some_and(ident)
    })
}

#[test]
fn no_file_outside_a_forms_folder_names_its_certificate_type() {
    // One folder per certificate form (`worker/barrier/src/forms/X/`), its boundary type
    // `XCertificate` named only there and in the one enum over the forms
    // (`forms/certified.rs`): every other file takes a certificate as `Certificate` /
    // `Certified`, never as another form's type.
    let forms_dir = root().join("worker/barrier/src/forms");
    let forms: Vec<String> = std::fs::read_dir(&forms_dir)
        .expect("forms/")
        .flatten()
        .filter(|e| e.path().is_dir())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    for f in ["sos", "cegis", "tube", "exp"] {
        assert!(forms.iter().any(|x| x == f), "forms/{f}/ exists: {forms:?}");
    }
    let mut files = Vec::new();
    for top in ["worker", "coordinator", "protocol", "python"] {
        sources(&root().join(top), &mut files);
    }
    let enum_file = forms_dir.join("certified.rs");
    let mut offenders = Vec::new();
    for form in &forms {
        let mut cs = form.chars();
        let ty = match cs.next() {
            Some(c) => format!("{}{}Certificate", c.to_uppercase(), cs.as_str()),
            None => continue,
        };
        let own = forms_dir.join(form);
        for file in files
            .iter()
            .filter(|p| !p.starts_with(&own) && **p != enum_file)
        {
            let text = std::fs::read_to_string(file).expect("readable");
            if names_identifier(&text, &ty) {
                offenders.push(format!("{} names `{ty}`", file.display()));
            }
        }
    }
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
    assert!(names_identifier("a TubeCertificate;", "TubeCertificate"));
    assert!(!names_identifier("TubeCertificates", "TubeCertificate"));
}
