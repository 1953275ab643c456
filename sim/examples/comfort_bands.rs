//! Where a comfort ride's vibration lies: the seat's specific force on one axis of one protocol
//! condition, raw and weighted, per one-third-octave band from 0.5 to 100 Hz (`docs/design.md`,
//! "Ride comfort"). The shipped student (or, with a third argument `expert`, the walking expert),
//! seed 1, a 60 s record.
//!
//! `cargo run --release -p sim --example comfort_bands -- roll-iso-a-1.0 2` (axis 0 x, 1 y, 2 z)

use sim::comfort::iso2631::{W_D, W_K};
use sim::comfort::{RideOptions, protocol::named, ride};
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::robot::{RobotModel, default_urdf_path};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "roll-iso-a-1.0".into());
    let axis: usize = args.next().map_or(Ok(2), |s| s.parse())?;
    let driver = match args.next().as_deref() {
        Some("expert") => sim::scenario::Driver::WalkingExpert,
        _ => sim::scenario::Driver::Controller,
    };
    let condition = named(&name).ok_or("unknown condition (sim comfort --list)")?;
    let model = RobotModel::from_urdf_file(&default_urdf_path())?;
    let policy = PolicyData::load(&default_policy_path().0)?;
    let options = RideOptions {
        record_s: 60.0,
        driver,
        ..RideOptions::default()
    };
    let r = ride(&model, &policy, condition, &options);
    let fs = r.sample_rate_hz;
    let x: Vec<f64> = r
        .samples
        .iter()
        .map(|s| f64::from(s.specific_force_m_s2[axis.min(2)]))
        .collect();
    let weighting = if axis == 2 { W_K } else { W_D };
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut input: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut input, &mut spectrum)?;
    let centres: Vec<f64> = (-3..=20).map(|k| 10f64.powf(f64::from(k) / 10.0)).collect();
    let mut bands = vec![(0.0, 0.0); centres.len()];
    let mut total = 0.0;
    for (k, c) in spectrum.iter().enumerate() {
        let f = k as f64 * fs / n as f64;
        let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
        let power = one_sided * c.norm_sqr() / (n as f64 * n as f64);
        let g2 = weighting.gain(f).powi(2);
        total += power * g2;
        let edge = 10f64.powf(0.05);
        if let Some(b) = centres.iter().position(|c| f >= c / edge && f < c * edge) {
            bands[b].0 += power;
            bands[b].1 += power * g2;
        }
    }
    println!(
        "{name}, axis {axis}: a_w {:.3} m/s^2 ({:?})",
        total.sqrt(),
        r.end
    );
    for (c, (raw, weighted)) in centres.iter().zip(bands) {
        println!(
            "{c:7.2} Hz  raw r.m.s. {:.3}  weighted {:.3} m/s^2",
            raw.sqrt(),
            weighted.sqrt()
        );
    }
    Ok(())
}
