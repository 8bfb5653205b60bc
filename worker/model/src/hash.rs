//! The one content hash of the workspace: FNV-1a, 64-bit.
//!
//! Used where a short, stable, platform-independent hash of a canonical text is needed: the
//! per-parameter stream of [`Case::parameters_for`](crate::Case::parameters_for), the job keys
//! of the barrier crate and the class keys of the composition. It is not cryptographic;
//! changing it changes every one of those values.

/// FNV-1a 64 of `bytes`: offset basis `0xcbf29ce484222325`, prime `0x100000001b3`, each byte
/// XORed in before the multiplication.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::fnv1a;

    #[test]
    fn known_values() {
        // Reference values of FNV-1a 64.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
