//! Stairs and boxes with vertical faces: cuboid compounds (what `sim` uses) against a 0.02 m height
//! field of the same heights. `cargo run --release -p sim --example faces`
use controller::layout::LocomotionMode;
use rand::SeedableRng;
use rapier3d::math::Pose;
use sim_core::robot::{MassRandomisation, RobotModel, default_urdf_path};
use sim_core::spawn::{hold_frame, place_on_ground, posture};
use sim_core::terrain::{HeightGrid, ROUGH_SET, SubTerrain, Terrain, Tile, TileGeometry};
use sim_core::world::{PhysicsConfig, SimWorld};

fn rate(m: &RobotModel, terrain: Terrain, x: f32) -> (f64, f64) {
    let q = posture(LocomotionMode::Walking);
    let t = std::time::Instant::now();
    let mut w = SimWorld::new(
        m,
        terrain,
        Pose::IDENTITY,
        &q,
        MassRandomisation::default(),
        PhysicsConfig::default(),
    );
    let build = t.elapsed().as_secs_f64() * 1e3;
    place_on_ground(&mut w, x, 0.1, 0.0, &q);
    w.set_command(hold_frame(&q, LocomotionMode::Walking));
    let t = std::time::Instant::now();
    for _ in 0..1000 {
        w.step_tick();
    }
    (1000.0 / t.elapsed().as_secs_f64(), build)
}

fn main() {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for (kind, x) in [(SubTerrain::Boxes, 2.0), (SubTerrain::PyramidStairs, 2.2)] {
        let tile = Tile::generate(kind, 0.8, [0.0, 0.0], &ROUGH_SET, &mut rng);
        let fine = Tile {
            geometry: TileGeometry::Grid(HeightGrid::sample(
                401,
                401,
                0.02,
                [-4.0, -4.0],
                |x, y| tile.local_height_m(x, y),
            )),
            ..tile.clone()
        };
        let (a, ba) = rate(&m, Terrain::single(tile), x);
        let (b, bb) = rate(&m, Terrain::single(fine), x);
        println!(
            "{kind:?}: cuboids {a:.0} ticks/s (build {ba:.2} ms), 0.02 m height field {b:.0} ticks/s (build {bb:.2} ms)"
        );
    }
}
