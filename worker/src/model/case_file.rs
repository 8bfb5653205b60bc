//! Case-file parsing (TOML).
