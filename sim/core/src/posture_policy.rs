//! The posture student: a student-format policy file whose network outputs the posture of the mode
//! in its one-hot (wheels still), built by hand through the policy file format.
//!
//! It is a test instrument for what does not depend on training: the mode manager's transformation
//! in physics, the fail-safe's reactions in closed loop. Its hidden layers pass the one-hot through
//! (ELU is the identity on 0 and 1) and its output layer maps it onto the two postures.

use controller::layout::{
    ActionKind, NUM_POSITION_JOINTS, STUDENT_ACTION_DIM, STUDENT_OBS_DIM, WALKING_POSE_RAD,
    WHEELED_POSE_RAD,
};
use controller::policy::{PolicyHeader, encode_policy, encoded_len, pack_linear};

/// Index of the wheeled entry of the student observation's mode one-hot (the last two entries,
/// wheeled first: `LocomotionMode::one_hot`).
const ONE_HOT_WHEELED: usize = STUDENT_OBS_DIM - 2;

/// The posture student's policy file.
pub fn posture_student_bytes() -> Vec<u8> {
    let header = PolicyHeader::for_kind(ActionKind::Student, false);
    let dims = header.shape.dims();
    let mut params = Vec::with_capacity(header.param_count());
    for (layer, w) in dims.windows(2).enumerate() {
        let (n_in, n_out) = (w[0], w[1]);
        let mut row_major = vec![0.0f32; n_in * n_out];
        if layer == 0 {
            row_major[ONE_HOT_WHEELED] = 1.0;
            row_major[n_in + ONE_HOT_WHEELED + 1] = 1.0;
        } else if layer + 2 < dims.len() {
            row_major[0] = 1.0;
            row_major[n_in + 1] = 1.0;
        } else {
            debug_assert_eq!(n_out, STUDENT_ACTION_DIM);
            for o in 0..NUM_POSITION_JOINTS {
                row_major[o * n_in] = WHEELED_POSE_RAD[o];
                row_major[o * n_in + 1] = WALKING_POSE_RAD[o];
            }
        }
        let mut packed = vec![0.0f32; n_in * n_out];
        let ok = pack_linear(&row_major, n_in, n_out, &mut packed);
        debug_assert!(ok);
        params.extend_from_slice(&packed);
        params.extend(std::iter::repeat_n(0.0, n_out));
    }
    let mut out = vec![0u8; encoded_len(&header).unwrap_or(0)];
    let n = encode_policy(&header, &params, &mut out).unwrap_or(0);
    out.truncate(n);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::layout::{LocomotionMode, MAX_ACTION_DIM};
    use controller::policy::{Policy, PolicyFile};

    #[test]
    fn outputs_the_posture_of_the_one_hot_mode() {
        let bytes = posture_student_bytes();
        let file = PolicyFile::parse(&bytes).unwrap();
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params).unwrap();
        let policy = Policy::new(&file, &params).unwrap();
        for (mode, pose) in [
            (LocomotionMode::Wheeled, WHEELED_POSE_RAD),
            (LocomotionMode::Walking, WALKING_POSE_RAD),
        ] {
            let mut obs = [0.3f32; STUDENT_OBS_DIM];
            obs[ONE_HOT_WHEELED..].copy_from_slice(&mode.one_hot());
            let mut raw = [0.0; MAX_ACTION_DIM];
            assert!(policy.infer(&obs, &mut raw));
            for i in 0..STUDENT_ACTION_DIM {
                let want = if i < NUM_POSITION_JOINTS {
                    pose[i]
                } else {
                    0.0
                };
                assert!((raw[i] - want).abs() < 1e-6, "{mode:?} {i}: {}", raw[i]);
            }
        }
    }
}
