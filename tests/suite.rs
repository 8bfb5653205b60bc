//! The public benchmark suite (`examples/benchmarks/`, run by `deploy/suite.sh`) cannot rot:
//! `smallgain check` accepts every case file (nothing is solved), and every file starts with the
//! comment line naming its source that the suite's table reads.

use crate::common::*;

fn cases() -> Vec<std::path::PathBuf> {
    let dir = root().join("examples/benchmarks");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_benchmark_case_checks() {
    let files = cases();
    // The list: two-tank ring, building, Van der Pol ring, 1000 rooms, PRoTECT's four,
    // ARCH-COMP's three, the platoon.
    assert!(files.len() >= 12, "only {} case files", files.len());
    for f in &files {
        let path = f.to_string_lossy();
        let o = smallgain(&["check", &path]);
        assert_eq!(o.status.code(), Some(0), "{path}: {}", stderr(&o));
        assert!(stdout(&o).contains("ok"), "{path}: {}", stdout(&o));
    }
}

#[test]
fn every_benchmark_case_names_its_source() {
    for f in cases() {
        let text = std::fs::read_to_string(&f).expect("case file");
        let first = text.lines().next().unwrap_or_default();
        assert!(
            first.starts_with("# Source: ") && (first.contains("published") || first.contains("no published figure")),
            "{}: the first line must be `# Source: ...` with the published figure (or `no published figure`): {first}",
            f.display()
        );
    }
}
