//! FMI 3.0's dependency information from the variable table: what `<ModelStructure>` lists and
//! what fmi3GetVariableDependencies answers, computed by one function so they cannot differ.

use crate::fmi::model::{Causality, FmuModel, Initial, Variable};

/// Which dependencies apply: those of Initialization Mode (`<InitialUnknown>`) or of the
/// modes after it (`<Output>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Initialization,
    Simulation,
}

/// Whether `v` is an unknown of `phase` (FMI 3.0.2, section 2.4.8).
pub fn is_unknown<M: FmuModel>(v: &Variable<M>, phase: Phase) -> bool {
    v.causality == Causality::Output
        && match phase {
            Phase::Simulation => true,
            Phase::Initialization => matches!(
                v.effective_initial(),
                Some(Initial::Approx) | Some(Initial::Calculated)
            ),
        }
}

/// The knowns an unknown `v` of `phase` depends on, in table order: after initialization the
/// inputs (a Co-Simulation FMU's only knowns at a communication point), in Initialization
/// Mode also the parameters and the variables with `initial="exact"`.
pub fn knowns<M: FmuModel>(
    v: &Variable<M>,
    phase: Phase,
) -> impl Iterator<Item = &'static Variable<M>> + '_ {
    M::variables().iter().filter(move |k| {
        v.depends_on.contains(&k.name)
            && (phase == Phase::Initialization || k.causality == Causality::Input)
    })
}
