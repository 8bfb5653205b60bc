//! `smallgain export REPORT --to json|matlab|julia|sympy|c [-o FILE]`: the report's
//! certificates and controllers as a file another tool loads as it is (`crate::export`).
//! The default file is `certificate.{json,m,jl,py,c}` next to the report. Export converts, it
//! does not re-prove: `smallgain verify REPORT` checks the report first.

use crate::case_input::BadInput;
use crate::exit::Outcome;
use crate::export::{c, json, julia, matlab, sympy, Export};
use crate::options::ExportTarget;
use std::path::{Path, PathBuf};

/// The default file extension of a target.
fn extension(to: ExportTarget) -> &'static str {
    match to {
        ExportTarget::Json => "json",
        ExportTarget::Matlab => "m",
        ExportTarget::Julia => "jl",
        ExportTarget::Sympy => "py",
        ExportTarget::C => "c",
    }
}

/// `smallgain export`.
pub fn export(report: &Path, to: ExportTarget, out: Option<&Path>) -> anyhow::Result<Outcome> {
    let l = crate::report::load::load_report(report).map_err(|e| BadInput::new(e.to_string()))?;
    let e = Export::of(&l).map_err(|e| BadInput::new(format!("{}: {e}", report.display())))?;
    let file: PathBuf = match out {
        Some(f) => f.to_path_buf(),
        None => report
            .parent()
            .unwrap_or(Path::new("."))
            .join(format!("certificate.{}", extension(to))),
    };
    let text = match to {
        ExportTarget::Json => json::write(&e),
        ExportTarget::Matlab => {
            let stem = file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "certificate".into());
            let name = matlab::function_name(&stem);
            if name != stem {
                eprintln!(
                    "note: MATLAB calls a function file by its name: `{stem}` is not a valid \
                     function name, so the function is `{name}` (rename the file to {name}.m)"
                );
            }
            matlab::write(&e, &name)
        }
        ExportTarget::Julia => julia::write(&e),
        ExportTarget::Sympy => sympy::write(&e),
        ExportTarget::C => c::write(&e),
    };
    crate::output::write_atomic(&file, text.as_bytes())
        .map_err(|err| BadInput::new(err.to_string()))?;
    let exported = e.classes.iter().filter(|c| c.is_ok()).count();
    println!(
        "{}: {} of {} class certificate(s) exported to {}",
        report.display(),
        exported,
        e.classes.len(),
        file.display()
    );
    for (k, c) in e.classes.iter().enumerate() {
        if let Err((_, why)) = c {
            println!("  class {k}: not exported: {why}");
        }
    }
    Ok(Outcome::Verified)
}
