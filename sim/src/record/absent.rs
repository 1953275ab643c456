//! The recorder of a lab built without the `record` feature: there is none, and asking for one
//! says how to build it.

use std::path::{Path, PathBuf};

use experts::walking::WalkingTick;
use sim_core::SimError;
use sim_core::closed_loop::{ClosedLoop, TraceRow};
use sim_core::robot::RobotModel;
use sim_core::world::SimWorld;

use crate::scenario::TickObserver;

/// No recorder: this type has no values.
pub enum Recorder {}

impl Recorder {
    /// Always [`super::unavailable`].
    pub fn create(_path: &Path, _model: &RobotModel) -> Result<Self, SimError> {
        Err(super::unavailable())
    }

    /// Unreachable: there is no recorder to close.
    pub fn close(self) -> Result<PathBuf, SimError> {
        match self {}
    }
}

impl TickObserver for Recorder {
    fn start(&mut self, _: &SimWorld, _: &str) {
        match *self {}
    }
    fn tick(&mut self, _: &ClosedLoop<'_>, _: &TraceRow, _: Option<&WalkingTick>) {
        match *self {}
    }
    fn finish(&mut self, _: &str) {
        match *self {}
    }
}
