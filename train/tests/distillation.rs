//! Distillation: the student learns a teacher function from data, the best validation student is
//! kept, and collection under a teacher gives student-layout observations with the mode one-hot;
//! under a student driver (DAgger) the teacher still labels every row; the walking expert can label
//! the student's walking rows in a teacher's place.

use controller::layout::{ActionKind, STUDENT_OBS_DIM};
use controller::policy::Policy;
use experts::walking::{GaitParams, WalkingExperts};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::env::EnvConfig;
use sim_core::robot::{RobotModel, default_urdf_path};
use train::algorithms::{
    Dataset, DistillConfig, Distiller, TeacherNetwork, collect_student_rows, teacher_env_config,
};
use train::modules::{Batch, Mlp};

#[test]
fn student_learns_a_teacher_function() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let teacher = Mlp::new(&[6, 16, 16, 16, 3], 1.0, &mut rng);
    let n = 4000;
    let x = Batch::from_fn(n, 6, |_, _| rng.random_range(-1.0..1.0f32));
    let y = teacher.forward(&x);
    let mut data = Dataset {
        obs_dim: 6,
        act_dim: 3,
        ..Default::default()
    };
    for r in 0..n {
        data.obs.extend((0..6).map(|c| x[(r, c)]));
        data.act.extend((0..3).map(|c| 10.0 * y[(r, c)])); // outputs of order 1
    }
    let cfg = DistillConfig {
        learning_rate: 3e-3,
        batch_size: 256,
        max_epochs: 60,
        patience: 10,
        hidden: vec![32, 32, 32],
        ..DistillConfig::default()
    };
    let mut d = Distiller::new(6, 3, cfg);
    let logs = d.fit(&data, |_| {});
    let (first, best) = (
        logs[0].validation_loss,
        logs.iter()
            .map(|l| l.validation_loss)
            .fold(f32::INFINITY, f32::min),
    );
    println!(
        "validation loss: epoch 1 {first:.3e}, best {best:.3e} after {} epochs",
        logs.len()
    );
    assert!(best < 0.1 * first, "{first} -> {best}");
    let all: Vec<usize> = (0..n).collect();
    assert!(
        (d.loss(&data, &all) - best).abs() < 0.5 * best + 1e-4,
        "the best student is kept"
    );
}

fn fixture(name: &str) -> (Vec<u8>, Vec<f32>) {
    let bytes = std::fs::read(sim_core::policy_io::fixture_policy(name)).unwrap();
    let file = controller::policy::PolicyFile::parse(&bytes).unwrap();
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).unwrap();
    (bytes, params)
}

#[test]
fn collection_under_a_teacher_gives_student_rows() {
    let (bytes, params) = fixture("untrained_wheeled.postcard");
    let file = controller::policy::PolicyFile::parse(&bytes).unwrap();
    let policy = controller::policy::Policy::new(&file, &params).unwrap();
    assert_eq!(policy.kind(), ActionKind::Wheeled);
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let data = teacher_rows(model, &policy, None, 3, 5, 1);
    assert_eq!(data.len(), 15);
    assert_eq!(data.obs.len(), 15 * STUDENT_OBS_DIM);
    for row in data.obs.chunks(STUDENT_OBS_DIM) {
        assert_eq!(&row[STUDENT_OBS_DIM - 2..], &[1.0, 0.0], "wheeled one-hot");
    }
    // Wheeled labels: calves at -2.0 absolute (the teacher's fixed calf), as 20-d student actions.
    for a in data.act.chunks(20) {
        assert!(a[12..16].iter().all(|c| (c + 2.0).abs() < 1e-6));
    }
}

#[test]
fn a_student_labels_its_own_wheeled_rows_with_its_own_actions() {
    // `distill --wheeled student.postcard`: the anchor's rows are its own observations and its own
    // (clipped) actions on them, so a student fitted to them keeps its rolling.
    let (bytes, params) = fixture("student.postcard");
    let file = controller::policy::PolicyFile::parse(&bytes).unwrap();
    let student = controller::policy::Policy::new(&file, &params).unwrap();
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let cfg = teacher_env_config(ActionKind::Wheeled, 3, 4);
    let data = collect_student_rows(model, cfg, &mut TeacherNetwork::new(&student), None, 6);
    assert_eq!(data.len(), 18);
    for (obs, label) in data.obs.chunks(STUDENT_OBS_DIM).zip(data.act.chunks(20)) {
        assert_eq!(&obs[STUDENT_OBS_DIM - 2..], &[1.0, 0.0], "wheeled one-hot");
        let mut out = [0.0f32; 20];
        assert!(student.infer(obs, &mut out));
        let clipped = controller::actuate::clip_raw(&out).unwrap();
        assert_eq!(label, &clipped[..]);
    }
}

#[test]
fn under_a_student_driver_the_teacher_labels_the_rows() {
    let (tb, tp) = fixture("untrained_walking.postcard");
    let (sb, sp) = fixture("untrained_student.postcard");
    let tf = controller::policy::PolicyFile::parse(&tb).unwrap();
    let sf = controller::policy::PolicyFile::parse(&sb).unwrap();
    let teacher = controller::policy::Policy::new(&tf, &tp).unwrap();
    let student = controller::policy::Policy::new(&sf, &sp).unwrap();
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let driven = teacher_rows(model.clone(), &teacher, Some(&student), 3, 5, 1);
    assert_eq!(driven.len(), 15);
    for row in driven.obs.chunks(STUDENT_OBS_DIM) {
        assert_eq!(&row[STUDENT_OBS_DIM - 2..], &[0.0, 1.0], "walking one-hot");
    }
    // The first tick's state is the same either way (same seed, nothing has acted yet), so its
    // observations and the teacher's labels are too; later states differ with the driver.
    let own = teacher_rows(model, &teacher, None, 3, 5, 1);
    let first = 3 * STUDENT_OBS_DIM;
    assert_eq!(driven.obs[..first], own.obs[..first]);
    assert_eq!(driven.act[..3 * 20], own.act[..3 * 20]);
    assert_ne!(driven.obs[first..], own.obs[first..]);
    // Walking labels: wheels braked and steering straight, as the walking teacher commands.
    for a in driven.act.chunks(20) {
        assert!(a[8..12].iter().chain(&a[16..]).all(|&x| x == 0.0), "{a:?}");
    }
}

#[test]
fn the_walking_expert_labels_student_rows_as_it_labels_its_clone() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let gait = GaitParams::default();
    let rows = expert_rows(model.clone(), EnvConfig::walking(3, 2), gait, None, 6);
    assert_eq!(rows.len(), 18);
    assert_eq!(
        rows,
        expert_rows(model.clone(), EnvConfig::walking(3, 2), gait, None, 6)
    );
    for row in rows.obs.chunks(STUDENT_OBS_DIM) {
        assert_eq!(&row[STUDENT_OBS_DIM - 2..], &[0.0, 1.0], "walking one-hot");
    }
    // The same episodes with the expert driving: its teacher-space labels, mapped to joint targets
    // (0.1 a + the walking pose), are the student's labels, wheels braked and steering straight.
    let clone_rows = {
        let mut expert = WalkingExperts::with_gait(3, gait);
        let env = sim_core::env::VecEnv::new(model.clone(), EnvConfig::walking(3, 2));
        train::algorithms::collect_teacher_rows(env, &mut expert, None, 0.0, 0.0, 6, 2)
    };
    for (student, teacher) in rows.act.chunks(20).zip(clone_rows.act.chunks(12)) {
        let mut raw = [0.0; controller::layout::MAX_ACTION_DIM];
        raw[..12].copy_from_slice(teacher);
        let clipped = controller::actuate::clip_raw(&raw).unwrap();
        let expected = controller::actuate::as_student_action(
            ActionKind::Walking,
            controller::layout::LocomotionMode::Walking,
            &clipped,
        );
        assert_eq!(student, &expected[..]);
        assert!(
            student[8..12]
                .iter()
                .chain(&student[16..])
                .all(|&x| x == 0.0)
        );
    }
    // Under a student driver the expert still labels every row, from the states the student reaches.
    let (sb, sp) = fixture("untrained_student.postcard");
    let sf = controller::policy::PolicyFile::parse(&sb).unwrap();
    let student = controller::policy::Policy::new(&sf, &sp).unwrap();
    let driven = expert_rows(model, EnvConfig::walking(3, 2), gait, Some(&student), 6);
    assert_eq!(driven.len(), 18);
    let first = 3 * STUDENT_OBS_DIM;
    assert_eq!(driven.obs[..first], rows.obs[..first]);
    assert_ne!(driven.obs[first..], rows.obs[first..]);
}

/// A teacher's student rows in its mode's training environments, all ten levels (`distill`'s
/// collection of a teacher), driven by the teacher or by `driver`.
fn teacher_rows(
    model: RobotModel,
    teacher: &Policy<'_>,
    driver: Option<&Policy<'_>>,
    envs: usize,
    steps: usize,
    seed: u64,
) -> Dataset {
    let cfg = teacher_env_config(teacher.kind(), envs, seed);
    collect_student_rows(model, cfg, &mut TeacherNetwork::new(teacher), driver, steps)
}

/// The walking expert's student rows in the environments of `cfg`, driven by it or by `driver`.
fn expert_rows(
    model: RobotModel,
    cfg: EnvConfig,
    gait: GaitParams,
    driver: Option<&Policy<'_>>,
    steps: usize,
) -> Dataset {
    let mut expert = WalkingExperts::with_gait(cfg.num_envs, gait);
    collect_student_rows(model, cfg, &mut expert, driver, steps)
}
