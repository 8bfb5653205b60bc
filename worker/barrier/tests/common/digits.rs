//! Tampering with printed numbers: shared by the barrier tests and the end-to-end tests
//! (`tests/common.rs` includes this file).

/// `text` with the last digit of its first printed coefficient (the digits before the first
/// monomial's `*`) changed by five units: one unit may round to the same `f64`.
pub fn bump_last_digit(text: &str) -> String {
    let pos = text
        .char_indices()
        .filter(|(_, c)| c.is_ascii_digit())
        .map(|(i, _)| i)
        .take_while(|&i| !text[..i].contains('*'))
        .last()
        .expect("a digit before the first monomial");
    let d = text.as_bytes()[pos] - b'0';
    let new = (d + 5) % 10;
    format!("{}{}{}", &text[..pos], new, &text[pos + 1..])
}
