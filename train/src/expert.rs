//! The walking expert's options as `train eval --walking-expert`, `train warm-start --mode walking`
//! and `train distill --walking-expert` take them: which of [`experts::walking::GaitParams`]'s
//! terrain refinements to switch off or tune (a diagnosis, or to reproduce a run made before them).

use experts::walking::GaitParams;

/// Switches for the walking expert's terrain refinements (both on by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::Args)]
pub struct ExpertOptions {
    /// The walking expert keeps footholds that land on step and box edges instead of moving them
    /// to flat ground nearby (`experts::walking::foothold`; before 2026-12-18's tenth session).
    #[arg(long)]
    pub expert_footholds_on_edges: bool,
    /// The walking expert lifts each swing over the higher of lift-off and touch-down only, not
    /// over the highest ground between them (before 2026-12-18's tenth session).
    #[arg(long)]
    pub expert_apex_over_ends: bool,
    /// How much of the terrain's slope the walking expert's base pitches to (`GaitParams::
    /// terrain_pitch_gain`; default 0.5, 0 keeps the base level as before 2026-12-19's twelfth
    /// session).
    #[arg(long, value_name = "GAIN")]
    pub expert_terrain_pitch_gain: Option<f32>,
}

impl ExpertOptions {
    /// The expert's gait with these switches.
    pub fn gait(&self) -> GaitParams {
        GaitParams {
            avoid_edges: !self.expert_footholds_on_edges,
            clear_path: !self.expert_apex_over_ends,
            terrain_pitch_gain: self
                .expert_terrain_pitch_gain
                .unwrap_or(GaitParams::default().terrain_pitch_gain),
            ..GaitParams::default()
        }
    }

    /// Whether any refinement is switched off.
    pub fn any(&self) -> bool {
        self.expert_footholds_on_edges
            || self.expert_apex_over_ends
            || self.expert_terrain_pitch_gain.is_some()
    }
}
