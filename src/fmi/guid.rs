//! Each model's GUID, derived from its interface: the modelDescription.xml this library writes
//! for it with the GUID and generationDateAndTime left empty, and the crate version. Nothing of
//! the compiler or the target enters it, so the binaries of every platform (and toolchain) share
//! one GUID, while any change to a variable, unit, capability or default experiment gives a new
//! one. The packer writes the same string into modelDescription.xml, and `fmi2Instantiate` and
//! the FMU-state deserializer compare against it.
use std::sync::OnceLock;

use super::xml::Template;

/// The same template the packer fills (src/bin/pack-fmu.rs).
const TEMPLATE: &str = include_str!("../../modelDescription.xml.in");

/// Models the GUID cache has room for (a unit test checks the registry fits).
const MAX_MODELS: usize = 16;

/// `{8-4-4-4-12}` hex GUID of `model_identifier` (empty for an identifier this library lacks).
pub fn guid(model_identifier: &str) -> String {
    // Computed once: fmi2Instantiate and the state functions call this on every use. Inline
    // bytes, not heap: a host that unloads the library would otherwise lose the blocks.
    static CACHE: OnceLock<[[u8; 38]; MAX_MODELS]> = OnceLock::new();
    let table = CACHE.get_or_init(|| {
        let mut table = [[0u8; 38]; MAX_MODELS];
        for (slot, e) in table.iter_mut().zip(&crate::fmus::REGISTRY) {
            slot.copy_from_slice(of_interface(&interface(e.model_description)).as_bytes());
        }
        table
    });
    crate::fmus::REGISTRY
        .iter()
        .take(MAX_MODELS)
        .position(|e| e.model_identifier == model_identifier)
        .map(|i| String::from_utf8_lossy(&table[i]).into_owned())
        .unwrap_or_default()
}

/// The interface as written into modelDescription.xml, without GUID and generation date.
pub fn interface(model_description: fn(&Template) -> String) -> String {
    // The template without the placeholder: model_description() then needs no GUID (no cycle).
    let text = TEMPLATE.replace("@GUID@", "");
    model_description(&Template {
        text: &text,
        version: env!("CARGO_PKG_VERSION"),
        generation_date_and_time: "",
    })
}

/// The GUID of an interface text: FNV-1a 128 over the crate version and the text.
pub fn of_interface(interface: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for part in [env!("CARGO_PKG_VERSION").as_bytes(), interface.as_bytes()] {
        // Length-prefixed, so that the parts cannot run into each other.
        for &b in (part.len() as u64).to_le_bytes().iter().chain(part) {
            h ^= b as u128;
            h = h.wrapping_mul(0x0000000001000000000000000000013B);
        }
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
        let a = super::guid("TrackedVehicle");
        assert_eq!(a, super::guid("TrackedVehicle"));
        assert_ne!(a, super::guid("Drivetrain"));
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
    }

    #[test]
    fn every_model_has_its_own_guid() {
        let reg = &crate::fmus::REGISTRY;
        assert!(reg.len() <= super::MAX_MODELS);
        let mut all: Vec<String> = reg.iter().map(|e| super::guid(e.model_identifier)).collect();
        assert!(all.iter().all(|g| g.len() == 38));
        all.sort();
        all.dedup();
        assert_eq!(all.len(), reg.len());
        assert_eq!(super::guid("NoSuchModel"), "");
    }

    #[test]
    fn guid_follows_the_interface() {
        let entry = &crate::fmus::REGISTRY[0];
        let text = super::interface(entry.model_description);
        assert_eq!(super::of_interface(&text), super::guid(entry.model_identifier));
        // The interface holds no GUID (no cycle) and no date (same GUID on every rebuild).
        assert!(text.contains("guid=\"\"") && text.contains("generationDateAndTime=\"\""));
        // One changed attribute of one variable is another interface, so another GUID.
        let changed = text.replacen("causality=\"input\"", "causality=\"parameter\"", 1);
        assert_ne!(changed, text);
        assert_ne!(super::of_interface(&changed), super::guid(entry.model_identifier));
    }
}
