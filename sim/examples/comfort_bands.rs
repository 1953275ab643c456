use sim::comfort::{RideOptions, protocol::named, ride};
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::robot::{RobotModel, default_urdf_path};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("roll-iso-a-1.0".into());
    let axis: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(2);
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&default_policy_path().0).unwrap();
    let r = ride(
        &model,
        &policy,
        named(&name).unwrap(),
        &RideOptions {
            record_s: 60.0,
            ..Default::default()
        },
    );
    let fs = r.sample_rate_hz;
    let x: Vec<f64> = r
        .samples
        .iter()
        .map(|s| s.specific_force_m_s2[axis] as f64)
        .collect();
    let w = if axis == 2 {
        sim::comfort::iso2631::W_K
    } else {
        sim::comfort::iso2631::W_D
    };
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut inp: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let mut sp = fft.make_output_vec();
    fft.process(&mut inp, &mut sp).unwrap();
    let mut total = 0.0;
    let bands: Vec<f64> = (-3..=20).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
    let mut pw = vec![(0.0, 0.0); bands.len()];
    for (k, c) in sp.iter().enumerate() {
        let f = k as f64 * fs / n as f64;
        let p = c.norm_sqr() * if k == 0 || k == n / 2 { 1.0 } else { 2.0 } / (n as f64 * n as f64);
        let g = w.gain(f);
        total += p * g * g;
        for (b, c) in bands.iter().enumerate() {
            if f >= c / 1.122 && f < c * 1.122 {
                pw[b].0 += p;
                pw[b].1 += p * g * g;
            }
        }
    }
    println!("{name} axis {axis}: a_w {:.3}", total.sqrt());
    for (b, c) in bands.iter().enumerate() {
        println!(
            "{:7.2} Hz  raw rms {:.3}  weighted {:.3}",
            c,
            pw[b].0.sqrt(),
            pw[b].1.sqrt()
        );
    }
}
