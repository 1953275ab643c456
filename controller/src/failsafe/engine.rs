//! The fail-safe mechanism: worst action wins, deferrable faults hold first with a delay that drains
//! faster than it refills, and stops latch until a reset while the conditions are clear.

use super::policy::rule_for;
use super::{Action, Condition, FaultFlags};
use crate::time::{Duration, Instant};

/// How long deferrable faults may hold before they escalate: 0.2 s, ten ticks at 50 Hz. Long enough
/// to ride out a few lost or corrupt frames, short enough that a robot rolling at 1 m/s covers 0.2 m
/// on held targets with its wheels already braking.
pub const HOLD_DELAY: Duration = Duration::from_millis(200);

/// The hold delay refills this many times slower than it drains, so a flickering fault cannot
/// postpone its action forever: at any duty cycle above 1 / (1 + 4) = 20 % it escalates.
pub const HOLD_REFILL_SLOWDOWN: u64 = 4;

/// The fail-safe's answer for one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Decision {
    /// The action to carry out.
    pub action: Action,
    /// The condition behind it (`None` with [`Action::None`]).
    pub reason: Option<Condition>,
}

/// The fail-safe engine's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Failsafe {
    hold_left_us: u64,
    latched: Option<Decision>,
    last_update: Option<Instant>,
}

impl Default for Failsafe {
    fn default() -> Self {
        Self::new()
    }
}

impl Failsafe {
    /// No latched stop and a full hold delay.
    pub const fn new() -> Self {
        Self {
            hold_left_us: HOLD_DELAY.total_micros(),
            latched: None,
            last_update: None,
        }
    }

    /// The latched stop, if any.
    pub fn latched(&self) -> Option<Decision> {
        self.latched
    }

    /// What is left of the hold delay.
    pub fn hold_left(&self) -> Duration {
        Duration::from_micros(self.hold_left_us)
    }

    /// One tick at `now` with the conditions `flags`. `reset_requested` releases a latched stop if no
    /// active condition asks for [`Action::Hold`] or worse (warnings may stay on); otherwise it is
    /// ignored. Time that does not advance counts as zero.
    pub fn update(&mut self, now: Instant, flags: &FaultFlags, reset_requested: bool) -> Decision {
        let dt_us = self
            .last_update
            .and_then(|t| now.checked_since(t))
            .map_or(0, Duration::total_micros);
        self.last_update = Some(now);

        let deferring = Condition::ALL
            .iter()
            .any(|&c| flags.is_active(c) && rule_for(c).deferrable);
        self.hold_left_us = if deferring {
            self.hold_left_us.saturating_sub(dt_us)
        } else {
            (self.hold_left_us + dt_us / HOLD_REFILL_SLOWDOWN).min(HOLD_DELAY.total_micros())
        };

        let mut worst = Decision::default();
        let mut blocks_reset = false;
        for c in Condition::ALL {
            if !flags.is_active(c) {
                continue;
            }
            let rule = rule_for(c);
            blocks_reset |= rule.action >= Action::Hold;
            let action = if rule.deferrable && self.hold_left_us > 0 {
                Action::Hold
            } else {
                rule.action
            };
            if action > worst.action {
                worst = Decision {
                    action,
                    reason: Some(c),
                };
            }
        }

        if reset_requested && !blocks_reset {
            self.latched = None;
        }
        if worst.action.latches() && self.latched.is_none_or(|l| worst.action > l.action) {
            self.latched = Some(worst);
        }
        match self.latched {
            Some(l) if l.action >= worst.action => l,
            _ => worst,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_ms(ms: u64) -> Instant {
        Instant::from_millis(ms)
    }

    #[test]
    fn worst_action_wins_and_names_its_reason() {
        let mut f = Failsafe::new();
        let flags = FaultFlags {
            tilt_high: true,
            fallen: true,
            ..FaultFlags::default()
        };
        let d = f.update(at_ms(0), &flags, false);
        assert_eq!(d.action, Action::Damp);
        assert_eq!(d.reason, Some(Condition::Fallen));
    }

    #[test]
    fn a_flickering_fault_cannot_postpone_its_stop() {
        let mut f = Failsafe::new();
        let bad = FaultFlags {
            frame_missing: true,
            ..FaultFlags::default()
        };
        let good = FaultFlags::default();
        let mut t = 0;
        let mut stopped_at = None;
        // One tick in three missing (33 % duty, above the 20 % the refill rate forgives).
        for tick in 0..300 {
            t += 20;
            let flags = if tick % 3 == 0 { bad } else { good };
            if f.update(at_ms(t), &flags, false).action == Action::SafeStop {
                stopped_at = Some(t);
                break;
            }
        }
        assert!(stopped_at.is_some(), "flicker postponed the stop forever");
    }
}
