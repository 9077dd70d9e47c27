//! Deterministic IFC GlobalIds: 128 bits of SHA-256 over a stable key (asset kind + asset id), in
//! IFC's 22-character base-64 form. The same asset always gets the same GlobalId, so re-exports
//! can be diffed and merged by BIM tools.

use sha2::{Digest, Sha256};

const ALPHABET: &[u8; 64] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";

/// Encodes 128 bits as an IFC GlobalId (first character carries 2 bits, the other 21 carry 6).
pub fn encode(bits: u128) -> String {
    let mut out = [0u8; 22];
    let mut v = bits;
    for k in (0..22).rev() {
        out[k] = ALPHABET[(v & 63) as usize];
        v >>= 6;
    }
    // 22 * 6 = 132 bits: the top 4 bits of the first digit are zero, so it is 0..3
    String::from_utf8(out.to_vec()).unwrap_or_default()
}

/// The GlobalId for `key` (e.g. `"well/W-001"`), under a namespace so other tools' ids differ.
pub fn global_id(key: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"wellbim-ifc-guid\0");
    h.update(key.as_bytes());
    let d = h.finalize();
    let mut b = [0u8; 16];
    b.copy_from_slice(&d[..16]);
    encode(u128::from_be_bytes(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guids_are_22_chars_stable_and_distinct() {
        let a = global_id("well/W-1");
        assert_eq!(a.len(), 22);
        assert!(matches!(a.as_bytes()[0], b'0'..=b'3'));
        assert_eq!(a, global_id("well/W-1"));
        assert_ne!(a, global_id("well/W-2"));
        assert_eq!(encode(0), "0000000000000000000000");
        assert_eq!(encode(u128::MAX), "3$$$$$$$$$$$$$$$$$$$$$");
    }
}
