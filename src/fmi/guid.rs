//! Each model's GUID: derived from the build fingerprint (build.rs hashes everything that
//! determines the binary and the interface) and the model identifier. The packer writes the
//! same string into modelDescription.xml, and `fmi2Instantiate` compares against it.

/// The build's fingerprint, 32 hex digits.
pub const BUILD_FINGERPRINT: &str = env!("TVFMU_BUILD_FINGERPRINT");

/// `{8-4-4-4-12}` hex GUID of `model_identifier` in this build.
pub fn guid(model_identifier: &str) -> String {
    // FNV-1a 128 over fingerprint, a separator and the identifier.
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for &b in BUILD_FINGERPRINT
        .as_bytes()
        .iter()
        .chain(b"/")
        .chain(model_identifier.as_bytes())
    {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn guid_is_stable_and_per_model() {
        let a = super::guid("ModelA");
        assert_eq!(a, super::guid("ModelA"));
        assert_ne!(a, super::guid("ModelB"));
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
    }
}
