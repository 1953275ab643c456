//! The walking expert's options as `train eval --walking-expert`, `train warm-start --mode walking`
//! and `train distill --walking-expert` take them: which of [`sim::walking_expert::GaitParams`]'s
//! terrain refinements to switch off (a diagnosis, or to reproduce a run made before them).

use sim::walking_expert::GaitParams;

/// Switches for the walking expert's terrain refinements (both on by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::Args)]
pub struct ExpertOptions {
    /// The walking expert keeps footholds that land on step and box edges instead of moving them
    /// to flat ground nearby (`sim::walking_expert::foothold`; before 2026-12-18's tenth session).
    #[arg(long)]
    pub expert_footholds_on_edges: bool,
    /// The walking expert lifts each swing over the higher of lift-off and touch-down only, not
    /// over the highest ground between them (before 2026-12-18's tenth session).
    #[arg(long)]
    pub expert_apex_over_ends: bool,
}

impl ExpertOptions {
    /// The expert's gait with these switches.
    pub fn gait(&self) -> GaitParams {
        GaitParams {
            avoid_edges: !self.expert_footholds_on_edges,
            clear_path: !self.expert_apex_over_ends,
            ..GaitParams::default()
        }
    }

    /// Whether any refinement is switched off.
    pub fn any(&self) -> bool {
        self.expert_footholds_on_edges || self.expert_apex_over_ends
    }
}
