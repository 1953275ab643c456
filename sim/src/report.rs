//! The run folder: the per-tick trace (CSV), the summary (JSON) and plots (SVG).

use std::path::Path;

pub use sim_plot::{ColouredSeries, coloured_line_plot, line_plot};

use crate::scenario::RunResult;
use crate::table::csv_of_named;
use controller::layout::{JOINTS, NUM_JOINTS};
use controller::mode::ModeState;
use sim_core::closed_loop::TraceRow;
use sim_core::error::SimError;

/// Joints plotted as target against position (front-left leg): hip, upper1, upper2, lower.
const PLOTTED_JOINTS: [(usize, &str); 4] = [
    (0, "FL_hip"),
    (4, "FL_upper1"),
    (8, "FL_upper2"),
    (12, "FL_lower"),
];

/// Writes `trace.csv`, `summary.json`, `trajectory.svg`, `base_height.svg`, `joints.svg` and
/// `passenger_acceleration.svg` into `dir` (created if missing).
pub fn write_run(dir: &Path, result: &RunResult) -> Result<(), SimError> {
    sim_core::error::create_dir(dir)?;
    sim_core::error::write_file(&dir.join("trace.csv"), trace_csv(&result.rows))?;
    let json = serde_json::to_string_pretty(&result.summary)
        .map_err(|e| SimError::encode("summary.json", e))?;
    sim_core::error::write_file(&dir.join("summary.json"), json + "\n")?;
    let rows = &result.rows;
    let plot =
        |name: &str, title: &str, xl: &str, yl: &str, series: Vec<(String, Vec<(f64, f64)>)>| {
            line_plot(&dir.join(name), title, xl, yl, &series)
                .map_err(|e| SimError::encode(name, e))
        };
    plot(
        "trajectory.svg",
        "Base trajectory",
        "x [m]",
        "y [m]",
        vec![(
            "base".into(),
            rows.iter()
                .map(|r| (r.base_m[0] as f64, r.base_m[1] as f64))
                .collect(),
        )],
    )?;
    plot(
        "base_height.svg",
        "Base height",
        "t [s]",
        "z [m]",
        vec![(
            "base z".into(),
            rows.iter().map(|r| (r.t_s, r.base_m[2] as f64)).collect(),
        )],
    )?;
    let mut joints = Vec::new();
    for (j, name) in PLOTTED_JOINTS {
        joints.push((
            format!("{name} target"),
            rows.iter().map(|r| (r.t_s, r.targets[j] as f64)).collect(),
        ));
        joints.push((
            format!("{name} position"),
            rows.iter().map(|r| (r.t_s, r.q[j] as f64)).collect(),
        ));
    }
    plot(
        "joints.svg",
        "Joint targets and positions",
        "t [s]",
        "angle [rad]",
        joints,
    )?;
    let acc = passenger_acceleration(rows);
    let axis = |k: usize| acc.iter().map(|(t, a)| (*t, a[k] as f64)).collect();
    plot(
        "passenger_acceleration.svg",
        "Passenger acceleration (world)",
        "t [s]",
        "a [m/s^2]",
        vec![
            ("x".into(), axis(0)),
            ("y".into(), axis(1)),
            ("z".into(), axis(2)),
        ],
    )?;
    Ok(())
}

/// Acceleration of the passenger's centre of mass by double differencing its position, as the
/// reference's sway analysis does (REFERENCE 8), m/s^2.
pub fn passenger_acceleration(rows: &[TraceRow]) -> Vec<(f64, [f32; 3])> {
    rows.windows(3)
        .map(|w| {
            let h = ((w[2].t_s - w[0].t_s) / 2.0) as f32;
            let a = core::array::from_fn(|k| {
                (w[2].passenger_m[k] - 2.0 * w[1].passenger_m[k] + w[0].passenger_m[k]) / (h * h)
            });
            (w[1].t_s, a)
        })
        .collect()
}

/// A controller state in words (`walking`, `wheeled`, `transforming`, `safe stop`).
pub fn state_name(state: ModeState) -> &'static str {
    match state {
        ModeState::Walking => "walking",
        ModeState::Wheeled => "wheeled",
        ModeState::Transforming => "transforming",
        ModeState::SafeStop => "safe stop",
    }
}

/// The trace as CSV (modes, actions and reasons by name); floats print in Rust's shortest
/// round-trip form, so the file reproduces every bit.
pub fn trace_csv(rows: &[TraceRow]) -> String {
    csv_of_named(rows.iter().map(trace_fields))
}

/// A trace row's columns, each named beside its value.
fn trace_fields(r: &TraceRow) -> Vec<(String, String)> {
    let mut f: Vec<(String, String)> = Vec::with_capacity(25 + 2 * NUM_JOINTS);
    let mut put = |name: &str, value: String| f.push((name.to_string(), value));
    put("t_s", r.t_s.to_string());
    let triples = [
        (["x_m", "y_m", "z_m"], r.base_m),
        (["roll_rad", "pitch_rad", "yaw_rad"], r.rpy_rad),
        (["vx_m_s", "vy_m_s", "wz_rad_s"], r.body_vel),
        (["cmd_vx", "cmd_vy", "cmd_wz"], r.command),
    ];
    for (names, values) in triples {
        for (n, v) in names.iter().zip(values) {
            put(n, v.to_string());
        }
    }
    put("requested_mode", format!("{:?}", r.requested_mode));
    put("mode", format!("{:?}", r.status.mode));
    put("state", state_name(r.status.state).to_string());
    put("action", format!("{:?}", r.status.action));
    put(
        "reason",
        r.status.reason.map_or(String::new(), |c| format!("{c:?}")),
    );
    put("stance_margin_m", r.status.stance_margin_m.to_string());
    put(
        "fault",
        r.status
            .fault
            .map_or("", sim_core::closed_loop::fault_name)
            .to_string(),
    );
    put("support_n", r.support_n.to_string());
    put("body_contact_n", r.body_contact_n.to_string());
    for (n, v) in ["passenger_x", "passenger_y", "passenger_z"]
        .iter()
        .zip(r.passenger_m)
    {
        put(n, v.to_string());
    }
    for (j, v) in JOINTS.iter().zip(r.targets) {
        put(&format!("target_{}", j.name), v.to_string());
    }
    for (j, v) in JOINTS.iter().zip(r.q) {
        put(&format!("q_{}", j.name), v.to_string());
    }
    f
}

/// Renders the SVG file `svg` to the PNG file `png` at twice its size (fonts from the system,
/// DejaVu Sans where installed; where no font is, the labels are left out).
pub fn svg_to_png(svg: &Path, png: &Path) -> Result<(), SimError> {
    let other = |e: String| SimError::encode(png.display().to_string(), e);
    let data = std::fs::read(svg).map_err(|e| SimError::read(svg, e))?;
    let mut options = resvg::usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_system_fonts();
    // plotters asks for "sans-serif"; fontdb maps it to Arial unless told otherwise.
    let sans = fonts
        .faces()
        .find(|f| f.families.iter().any(|(name, _)| name == "DejaVu Sans"))
        .or_else(|| fonts.faces().next())
        .and_then(|f| f.families.first().map(|(name, _)| name.clone()));
    if let Some(family) = sans {
        fonts.set_sans_serif_family(family);
    }
    let tree = resvg::usvg::Tree::from_data(&data, &options).map_err(|e| other(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(2 * size.width(), 2 * size.height())
        .ok_or_else(|| other(format!("{}: empty image", svg.display())))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(2.0, 2.0),
        &mut pixmap.as_mut(),
    );
    pixmap.save_png(png).map_err(|e| other(e.to_string()))
}
