//! The stance of one tick: which contacts support the robot, and the margin of its centre of mass.

use super::kinematics::{NOMINAL_COM_M, support_points};
use super::polygon::{MAX_CONTACTS, support_margin_m};
use crate::frame::{SensorFrame, ValidFrame};

/// Which contacts count as support.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupportSet {
    /// The feet that touch (walking).
    Feet,
    /// The knee wheels that touch (wheeled).
    Wheels,
    /// Every foot and wheel that touches (during a transformation).
    Any,
}

/// The stance of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stance {
    /// Signed margin of the centre of mass to the support polygon's boundary, m (positive inside;
    /// [`super::NO_SUPPORT_MARGIN_M`] without any contact).
    pub margin_m: f32,
    /// Number of contacts in the polygon.
    pub contacts: u8,
}

/// One tick's validated frame with its support margins, each support set evaluated at most once: the
/// controller's stance check and the mode manager's transformation checks share them. Not `Copy`: a
/// copy would cache apart from the original.
#[derive(Clone, Debug)]
pub struct TickStance<'f> {
    frame: ValidFrame<'f>,
    /// Margins already evaluated, m, in [`SupportSet`] order (feet, wheels, any).
    margins_m: [Option<f32>; 3],
}

impl<'f> TickStance<'f> {
    /// Nothing evaluated yet for `frame`: only a validated frame has a stance.
    pub fn new(frame: ValidFrame<'f>) -> Self {
        Self {
            frame,
            margins_m: [None; 3],
        }
    }

    /// The validated frame.
    pub fn valid_frame(&self) -> ValidFrame<'f> {
        self.frame
    }

    /// The frame's values.
    pub fn frame(&self) -> &'f SensorFrame {
        self.frame.frame()
    }

    /// The margin of the contacts of `set`, m ([`evaluate`]'s), evaluated on the first call.
    pub fn margin_m(&mut self, set: SupportSet) -> f32 {
        let slot = match set {
            SupportSet::Feet => &mut self.margins_m[0],
            SupportSet::Wheels => &mut self.margins_m[1],
            SupportSet::Any => &mut self.margins_m[2],
        };
        *slot.get_or_insert_with(|| evaluate(self.frame.frame(), set).margin_m)
    }
}

/// The stance of `frame` with the contacts of `set`, for the nominal centre of mass. The frame must
/// have been validated (finite joint angles and gravity direction); a degenerate gravity direction
/// gives [`super::NO_SUPPORT_MARGIN_M`].
pub fn evaluate(frame: &SensorFrame, set: SupportSet) -> Stance {
    let mut points = [[0.0f32; 3]; MAX_CONTACTS];
    let n = support_points(frame, set, &mut points);
    let g = frame.imu.projected_gravity;
    let up = [-g[0], -g[1], -g[2]];
    Stance {
        margin_m: support_margin_m(points.get(..n).unwrap_or_default(), NOMINAL_COM_M, up),
        contacts: n as u8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::FrameLimits;
    use crate::layout::WALKING_POSE_RAD;
    use crate::stance::NO_SUPPORT_MARGIN_M;
    use crate::time::Instant;

    #[test]
    fn tick_stance_evaluates_each_set_once_and_as_evaluate_does() {
        let mut frame = SensorFrame::resting(0, Instant::from_millis(0), WALKING_POSE_RAD);
        frame.foot_contact_force_n = [300.0; 4];
        let valid = ValidFrame::new(&frame, None, &FrameLimits::DEFAULT).expect("a resting frame");
        let mut stance = TickStance::new(valid);
        assert_eq!(stance.margins_m, [None; 3]);
        let feet = stance.margin_m(SupportSet::Feet);
        assert_eq!(feet, evaluate(&frame, SupportSet::Feet).margin_m);
        assert!(feet > 0.0, "standing on four feet: {feet}");
        assert_eq!(stance.margins_m, [Some(feet), None, None]);
        let any = stance.margin_m(SupportSet::Any);
        assert_eq!(any, evaluate(&frame, SupportSet::Any).margin_m);
        // No wheel touches: no support.
        assert_eq!(stance.margin_m(SupportSet::Wheels), NO_SUPPORT_MARGIN_M);
        assert_eq!(stance.margin_m(SupportSet::Feet), feet);
        assert_eq!(
            stance.margins_m,
            [Some(feet), Some(NO_SUPPORT_MARGIN_M), Some(any)]
        );
    }
}
