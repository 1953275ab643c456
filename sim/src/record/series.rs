//! The controller's signals of a run, one named scalar series each, as the recording's plots show
//! them under `signals/`.

use controller::layout::JOINTS;
use controller::stance::NO_SUPPORT_MARGIN_M;
use sim_core::closed_loop::TraceRow;

/// Named series, one value per tick, in a fixed order.
#[derive(Default)]
pub struct Series {
    names: Vec<String>,
    values: Vec<Vec<f64>>,
}

impl Series {
    /// Appends one tick's values.
    pub fn push(&mut self, row: &TraceRow) {
        let s = &row.status;
        let mut k = 0;
        let mut put = |name: &dyn Fn() -> String, v: f64| {
            if self.names.len() == k {
                self.names.push(name());
                self.values.push(Vec::new());
            }
            self.values[k].push(v);
            k += 1;
        };
        let f = |v: f32| f64::from(v);
        for (axis, v) in ["vx_m_s", "vy_m_s", "yaw_rate_rad_s"]
            .iter()
            .zip(row.command)
        {
            put(&|| format!("command/{axis}"), f(v));
        }
        for (axis, v) in ["vx_m_s", "vy_m_s", "yaw_rate_rad_s"]
            .iter()
            .zip(row.body_vel)
        {
            put(&|| format!("base/{axis}"), f(v));
        }
        for (axis, v) in ["roll_rad", "pitch_rad", "yaw_rad"].iter().zip(row.rpy_rad) {
            put(&|| format!("base/{axis}"), f(v));
        }
        put(&|| "base/z_m".into(), f(row.base_m[2]));
        put(&|| "mode/requested".into(), row.requested_mode as u8 as f64);
        put(&|| "mode/mode".into(), s.mode as u8 as f64);
        put(&|| "mode/state".into(), s.state as u8 as f64);
        put(&|| "failsafe/action".into(), s.action as u8 as f64);
        put(
            &|| "failsafe/reason".into(),
            s.reason.map_or(-1.0, |c| c as u8 as f64),
        );
        // No support polygon (fewer than three feet down, as in a trot's swing): a gap in the plot,
        // not the controller's -10 m sentinel.
        let margin_m = if s.stance_margin_m == NO_SUPPORT_MARGIN_M {
            f64::NAN
        } else {
            f(s.stance_margin_m)
        };
        put(&|| "stance/margin_m".into(), margin_m);
        put(&|| "contact/support_n".into(), f(row.support_n));
        put(&|| "contact/body_max_n".into(), f(row.body_contact_n));
        for (j, spec) in JOINTS.iter().enumerate() {
            put(
                &|| format!("joints/{}/target", spec.name),
                f(row.targets[j]),
            );
            put(&|| format!("joints/{}/position", spec.name), f(row.q[j]));
        }
    }

    /// Each series by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &[f64])> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.values.iter().map(Vec::as_slice))
    }
}
