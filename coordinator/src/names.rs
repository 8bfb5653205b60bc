//! Name lists as a user reads them: `p1, p2`, not Rust's `["p1", "p2"]`.

/// The names joined by `, ` (`-` for an empty list).
pub fn list<S: AsRef<str>>(names: &[S]) -> String {
    if names.is_empty() {
        return "-".to_string();
    }
    names
        .iter()
        .map(|n| n.as_ref())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::list;

    #[test]
    fn joins_without_quotes_or_brackets() {
        assert_eq!(list(&["T"]), "T");
        assert_eq!(list(&["p1".to_string(), "p2".to_string()]), "p1, p2");
        assert_eq!(list::<&str>(&[]), "-");
    }
}
