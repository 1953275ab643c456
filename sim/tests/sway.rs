//! `sim sway` end to end on a few environments: the shipped student's passenger tracks in both
//! modes, their figures, and the same bits from the same seed.

use controller::layout::LocomotionMode;
use sim::sway::{SwayConfig, analyse, collect, markdown_table, spectra_csv, write_report};
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};

#[test]
fn sway_figures_are_finite_and_repeat_bit_for_bit() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    let cfg = SwayConfig::reference(2, 7);
    let run = || {
        [LocomotionMode::Walking, LocomotionMode::Wheeled].map(|mode| {
            let tracks = collect(&model, &policy.policy(), mode, &cfg);
            assert_eq!(tracks.len(), 2);
            for t in &tracks {
                // Each first episode after its 2 s settle: at most 18 s at 50 Hz, and long enough
                // for a spectrum.
                assert!(
                    (100..=900).contains(&t.position_m.len()),
                    "{}",
                    t.position_m.len()
                );
                assert_eq!(t.position_m.len(), t.orientation.len());
            }
            analyse(mode, &tracks, &cfg)
        })
    };
    let a = run();
    for m in &a {
        for f in [&m.world, &m.seat] {
            assert!(f.vibration_total_m_s2.is_finite() && f.vibration_total_m_s2 > 0.0);
            for (axis, s) in f.axes.iter().zip(&f.spectra) {
                assert_eq!(s.density.len(), cfg.grid_points);
                assert!((0.0..=cfg.grid_max_hz).contains(&axis.dominant_hz));
                assert!(axis.band_power_m2_s4.is_finite() && axis.band_power_m2_s4 > 0.0);
            }
        }
    }
    let b = run();
    assert_eq!(spectra_csv(&a), spectra_csv(&b));
    assert_eq!(markdown_table(&a), markdown_table(&b));
    // The report folder: tables, data and both plot formats.
    let dir = std::env::temp_dir().join(format!("tqw-sway-{}", std::process::id()));
    write_report(&dir, &a, &cfg).unwrap();
    for name in [
        "report.md",
        "sway.csv",
        "sway.md",
        "sway.json",
        "psd_world_z.svg",
        "psd_seat_x.png",
    ] {
        let len = std::fs::metadata(dir.join(name)).unwrap().len();
        assert!(len > 100, "{name}: {len} bytes");
    }
    let png = std::fs::read(dir.join("psd_world_x.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_settle_at_each_episodes_start_is_left_out() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    let settled = SwayConfig::reference(2, 7);
    let from_start = SwayConfig {
        settle_s: 0.0,
        ..settled
    };
    let mode = LocomotionMode::Wheeled;
    let a = collect(&model, &policy.policy(), mode, &settled);
    let b = collect(&model, &policy.policy(), mode, &from_start);
    for (a, b) in a.iter().zip(&b) {
        // The same episodes, 2 s (100 ticks) shorter, and the same samples after them.
        assert_eq!(b.position_m.len(), a.position_m.len() + 100);
        assert_eq!(b.position_m[100..], a.position_m[..]);
    }
}
