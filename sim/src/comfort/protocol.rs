//! The ride-comfort protocol's conditions (`docs/design.md`, "Ride comfort"): what the robot rides
//! over, how fast, and which part of the ride is measured.

use controller::layout::LocomotionMode;
use sim_core::terrain::RoadClass;

/// The ground of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ground {
    /// A smooth, level floor.
    Smooth,
    /// A random road of an ISO 8608 class, two independent tracks
    /// ([`sim_core::terrain::Road`]).
    Road(RoadClass),
    /// A 1:12 ramp (the steepest a wheelchair ramp may be in most building codes) up to a 2 m
    /// platform and down again.
    Ramp,
    /// A 2 cm threshold: a raised 1.5 m plate with a 2 cm vertical edge up and one down.
    Threshold,
    /// The training's random-rough sub-terrain (uniform 2-10 cm height noise on a 0.1 m grid).
    Rough,
    /// A building staircase of 0.18 m risers on 0.28 m treads.
    Staircase,
}

impl Ground {
    /// A short name for tables (`road-A`).
    pub fn name(self) -> String {
        match self {
            Self::Smooth => "smooth".into(),
            Self::Road(c) => format!("ISO 8608 {}", c.name()),
            Self::Ramp => "1:12 ramp".into(),
            Self::Threshold => "2 cm threshold".into(),
            Self::Rough => "random rough".into(),
            Self::Staircase => "0.18 m staircase".into(),
        }
    }
}

/// What the robot does, and so which part of the ride is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Manoeuvre {
    /// A steady ride straight ahead: measured for the protocol's record length once the robot has
    /// settled and reached its speed.
    Steady,
    /// Over a feature (the ramp, the threshold): measured from 1.5 m before it to 1.5 m after it.
    Across,
    /// Up the staircase's first flight: measured from its foot to the landing's edge.
    Climb,
    /// Down the second flight: measured from the landing's edge to its foot.
    Descend,
    /// A transformation to the other mode from a standstill: measured from the request to 1 s after
    /// the controller reports the new mode.
    Transform,
    /// A stop from speed: measured from 2 s before the stop request to 5 s after it.
    Stop,
}

/// One condition of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Condition {
    /// Its name on the command line and in the report (`roll-smooth-1.0`).
    pub name: &'static str,
    /// The mode the ride starts in.
    pub mode: LocomotionMode,
    /// The ground.
    pub ground: Ground,
    /// The forward speed asked for, m/s (0 for a transformation).
    pub speed_m_s: f32,
    /// What is measured.
    pub manoeuvre: Manoeuvre,
}

impl Condition {
    /// Whether the walking expert can ride it: it walks, and a transformation is the controller's.
    pub fn expert_can_ride(&self) -> bool {
        self.mode == LocomotionMode::Walking && self.manoeuvre != Manoeuvre::Transform
    }
}

const fn condition(
    name: &'static str,
    mode: LocomotionMode,
    ground: Ground,
    speed_m_s: f32,
    manoeuvre: Manoeuvre,
) -> Condition {
    Condition {
        name,
        mode,
        ground,
        speed_m_s,
        manoeuvre,
    }
}

use Ground::*;
use LocomotionMode::{Walking, Wheeled};
use Manoeuvre::*;

/// Every condition, in the report's order: rolling, walking, then the changes of motion.
pub const PROTOCOL: [Condition; 21] = [
    condition("roll-smooth-0.5", Wheeled, Smooth, 0.5, Steady),
    condition("roll-smooth-1.0", Wheeled, Smooth, 1.0, Steady),
    condition("roll-smooth-1.5", Wheeled, Smooth, 1.5, Steady),
    condition("roll-iso-a-0.5", Wheeled, Road(RoadClass::A), 0.5, Steady),
    condition("roll-iso-a-1.0", Wheeled, Road(RoadClass::A), 1.0, Steady),
    condition("roll-iso-a-1.5", Wheeled, Road(RoadClass::A), 1.5, Steady),
    condition("roll-iso-b-0.5", Wheeled, Road(RoadClass::B), 0.5, Steady),
    condition("roll-iso-b-1.0", Wheeled, Road(RoadClass::B), 1.0, Steady),
    condition("roll-iso-b-1.5", Wheeled, Road(RoadClass::B), 1.5, Steady),
    condition("roll-ramp-1.0", Wheeled, Ramp, 1.0, Across),
    condition("roll-threshold-1.0", Wheeled, Threshold, 1.0, Across),
    condition("walk-flat-0.3", Walking, Smooth, 0.3, Steady),
    condition("walk-flat-0.5", Walking, Smooth, 0.5, Steady),
    condition("walk-rough-0.3", Walking, Rough, 0.3, Steady),
    condition("walk-rough-0.5", Walking, Rough, 0.5, Steady),
    condition("walk-stairs-up", Walking, Staircase, 0.5, Climb),
    condition("walk-stairs-down", Walking, Staircase, 0.5, Descend),
    condition("transform-to-wheeled", Walking, Smooth, 0.0, Transform),
    condition("transform-to-walking", Wheeled, Smooth, 0.0, Transform),
    condition("roll-stop-1.5", Wheeled, Smooth, 1.5, Stop),
    condition("walk-stop-0.5", Walking, Smooth, 0.5, Stop),
];

/// The condition named `name`.
pub fn named(name: &str) -> Option<&'static Condition> {
    PROTOCOL.iter().find(|c| c.name.eq_ignore_ascii_case(name))
}
