//! `train quantize` on the shipped student: calibrated on closed-loop observations of one seed and
//! measured on another's, the int8 student stays close to the f32 one, and GPTQ's compensated
//! rounding beats rounding each weight to the nearest step.

use controller::policy::int8::Int8PolicyFile;
use controller::policy::{Policy, Precision};
use sim_core::robot::{RobotModel, default_urdf_path};
use train::eval::closed_loop_observations;
use train::quantize::{QuantiseOptions, accuracy, quantise_file};

/// The robot and the shipped f32 student's bytes and parameters.
fn shipped_student() -> (RobotModel, Vec<u8>, Vec<f32>) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let path = sim_core::policy_io::fixture_policy("student.postcard");
    let (bytes, params) = train::policy_files::load_policy_file(&path).unwrap();
    (model, bytes, params)
}

#[test]
fn the_int8_student_stays_within_a_percent_rms_of_the_f32_one_and_gptq_beats_rounding() {
    let (model, bytes, params) = shipped_student();
    let f32_student = sim_core::policy_io::policy_of(&bytes, &params).unwrap();
    let calibration = closed_loop_observations(&model, &f32_student, 12, 80, 36);
    let measured = closed_loop_observations(&model, &f32_student, 12, 80, 1036);
    assert_eq!(calibration.len(), 2 * 12 * 80, "both modes");
    let report = |options| {
        let int8_bytes = quantise_file(&bytes, &params, &calibration, options).unwrap();
        assert!(
            int8_bytes.len() * 100 < bytes.len() * 26,
            "a quarter of the f32 file"
        );
        let int8_file = Int8PolicyFile::parse(&int8_bytes).unwrap();
        assert!(int8_file.header().normaliser, "the calibrated normaliser");
        let int8 = Policy::from_int8(&int8_file).unwrap();
        assert_eq!(int8.precision(), Precision::Int8);
        accuracy(&f32_student, &int8, &measured)
    };
    let gptq = report(QuantiseOptions::default());
    let nearest = report(QuantiseOptions {
        gptq: false,
        ..QuantiseOptions::default()
    });
    assert!(
        gptq.rms_relative_error < 0.01,
        "rms {} of an action's range",
        gptq.rms_relative_error
    );
    assert!(gptq.median_observation_error < 0.01, "{gptq:?}");
    assert!(
        gptq.rms_relative_error < 0.5 * nearest.rms_relative_error,
        "GPTQ {} against rounding {}",
        gptq.rms_relative_error,
        nearest.rms_relative_error
    );
}

#[test]
fn the_shipped_int8_student_is_what_train_quantize_writes_from_the_f32_one() {
    // `train quantize`'s defaults: 50 environments per mode for 100 ticks, seed 36, GPTQ.
    let (model, bytes, params) = shipped_student();
    let f32_student = sim_core::policy_io::policy_of(&bytes, &params).unwrap();
    let calibration = closed_loop_observations(&model, &f32_student, 50, 100, 36);
    let written = quantise_file(&bytes, &params, &calibration, QuantiseOptions::default()).unwrap();
    let shipped =
        std::fs::read(sim_core::policy_io::fixture_policy("student_int8.postcard")).unwrap();
    assert!(
        written == shipped,
        "fixtures/policy/student_int8.postcard is not `train quantize --out ...` of the shipped \
         student: quantise it again"
    );
}
