//! What the exported functions and the packer need to know of each model in this library, in
//! two lists made from one ([`fmi_models!`](crate::fmi_models)): the FMU's library refers only
//! to the first, so the XML writer (about 100 kB of code) stays in the packer.
use super::calling_sequence::Interface;
use super::instance::{Instance, Slave};
use super::logging::Logger;
use super::model::{Context, FmuModel};
use super::xml;

/// One FMU this library can be: `fmi2Instantiate` picks the entry whose GUID the host passes.
pub struct ModelEntry {
    pub model_identifier: &'static str,
    /// The GUID (src/fmi/guid.rs: from the interface).
    pub guid: fn() -> String,
    /// Whether the model offers Model Exchange besides Co-Simulation.
    pub model_exchange: fn() -> bool,
    pub create: fn(Interface, Context, Logger, bool) -> Box<dyn Slave>,
}

/// What the packer writes of one model.
pub struct PackEntry {
    pub model_identifier: &'static str,
    /// The GUID (src/fmi/guid.rs: from the interface).
    pub guid: fn() -> String,
    /// modelDescription.xml from the template and the variable table.
    pub model_description: fn(&xml::Template) -> String,
    /// The FMI 3.0 modelDescription.xml, from the same template and table.
    pub model_description_fmi3: fn(&xml::Template) -> String,
    /// The HTML variable table for documentation/index.html.
    pub documentation_table: fn() -> String,
    /// The Model Exchange section (states, event indicators) for documentation/index.html.
    pub model_exchange_documentation: fn() -> String,
    /// Problems of the variable table (empty = consistent).
    pub check_table: fn() -> Vec<String>,
}

fn create<M: FmuModel>(
    interface: Interface,
    context: Context,
    logger: Logger,
    logging_on: bool,
) -> Box<dyn Slave> {
    Box::new(Instance::<M>::of_interface(
        interface, context, logger, logging_on,
    ))
}

fn has_model_exchange<M: FmuModel>() -> bool {
    M::continuous().is_some()
}

impl ModelEntry {
    pub const fn of<M: FmuModel>() -> ModelEntry {
        ModelEntry {
            model_identifier: M::MODEL_IDENTIFIER,
            guid: super::guid::guid::<M>,
            model_exchange: has_model_exchange::<M>,
            create: create::<M>,
        }
    }
}

impl PackEntry {
    pub const fn of<M: FmuModel>() -> PackEntry {
        PackEntry {
            model_identifier: M::MODEL_IDENTIFIER,
            guid: super::guid::guid::<M>,
            model_description: xml::model_description::<M>,
            model_description_fmi3: super::fmi3::xml::model_description::<M>,
            documentation_table: xml::documentation_table::<M>,
            model_exchange_documentation: xml::model_exchange_documentation::<M>,
            check_table: xml::check_table::<M>,
        }
    }
}

/// Declares a library's models once, as `$registry` (`&[ModelEntry]`, for
/// [`export_fmi2!`](crate::export_fmi2)) and `$packaging` (`&[PackEntry]`, for the packer), in
/// the same order.
#[macro_export]
macro_rules! fmi_models {
    ($vis:vis static $registry:ident, $packaging:ident = [$($model:ty),+ $(,)?];) => {
        /// Every model the exported functions can instantiate (chosen by GUID).
        $vis static $registry: &[$crate::fmi::registry::ModelEntry] =
            &[$($crate::fmi::registry::ModelEntry::of::<$model>()),+];
        /// What the packer writes of each model of the registry, in its order.
        $vis static $packaging: &[$crate::fmi::registry::PackEntry] =
            &[$($crate::fmi::registry::PackEntry::of::<$model>()),+];
    };
}
