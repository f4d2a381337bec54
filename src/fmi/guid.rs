//! Each model's GUID, derived from its interface: the modelDescription.xml this library writes
//! for it with the GUID and generationDateAndTime left empty, and the crate version. Nothing of
//! the compiler or the target enters it, so the binaries of every platform (and toolchain) share
//! one GUID, while any change to a variable, unit, capability or default experiment gives a new
//! one. The packer writes the same string into modelDescription.xml, and `fmi2Instantiate` and
//! the FMU-state deserializer compare against it. Not cached: a few tens of microseconds per
//! call, at instantiation and (de)serialization only, and no heap kept by an unloadable library.
use super::model::FmuModel;
use super::xml::{model_description, Template};

/// The same template the packer fills (src/bin/pack-fmu).
const TEMPLATE: &str = include_str!("../../modelDescription.xml.in");

/// `{8-4-4-4-12}` hex GUID of model `M`.
pub fn guid<M: FmuModel>() -> String {
    of_interface(&interface(model_description::<M>))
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
    fn guid_is_stable_and_follows_the_text() {
        let a = super::of_interface("<fmiModelDescription a=\"1\"/>");
        assert_eq!(a, super::of_interface("<fmiModelDescription a=\"1\"/>"));
        assert_ne!(a, super::of_interface("<fmiModelDescription a=\"2\"/>"));
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
    }
}
