//! The content hashes of the case model: FNV-1a, 64-bit, and SHA-256 for the files a case
//! reads.
//!
//! FNV-1a is used where a short, stable, platform-independent hash of a canonical text is
//! needed: the per-parameter stream of [`Case::parameters_for`](crate::Case::parameters_for),
//! the job keys of the barrier crate and the class keys of the composition. It is not
//! cryptographic; changing it changes every one of those values. [`sha256_hex`] is the hash
//! of every file a case reads ([`crate::CaseFile`]), recorded in a report and recomputed by
//! `verify`.

/// FNV-1a 64 of `bytes`: offset basis `0xcbf29ce484222325`, prime `0x100000001b3`, each byte
/// XORed in before the multiplication.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// SHA-256 of `bytes`, lowercase hex (64 digits).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{fnv1a, sha256_hex};

    #[test]
    fn sha256_of_known_bytes() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn known_values() {
        // Reference values of FNV-1a 64.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
