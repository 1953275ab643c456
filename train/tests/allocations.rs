//! The learner's iteration loop does not allocate its batches: once the buffers exist (after a first
//! update or epoch of the same size), a PPO update and a distillation epoch allocate nothing the size
//! of a batch. What remains are small lists of parameter slices and `matrixmultiply`'s packing
//! buffers, which it allocates inside every sgemm call (bounded by its block sizes, not by the
//! batch). Watched by a global allocator of this test binary, which records the distinct sizes of
//! the allocations of at least 4 KiB: at two batch sizes those sets must be the same, and an
//! allocation that grows with the batch would differ between them.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use train::algorithms::{Dataset, DistillConfig, Distiller, Ppo, PpoConfig};

/// The largest single allocation (or `realloc` target) since the last reset, bytes.
static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// Allocations below this size are not recorded (slice lists, per-action vectors, rayon's
/// bookkeeping); a buffer of a batch of thousands of rows is far larger.
const RECORDED_FROM_BYTES: usize = 4096;

/// Set when [`SIZES`] was full (the check then fails rather than the allocator panicking).
static OVERFLOW: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The distinct sizes of at least [`RECORDED_FROM_BYTES`] since the last reset (0: an empty slot);
/// a fixed table, because an allocator cannot allocate to record.
static SIZES: [AtomicUsize; 256] = [const { AtomicUsize::new(0) }; 256];

fn record(size: usize) {
    LARGEST.fetch_max(size, Ordering::Relaxed);
    if size < RECORDED_FROM_BYTES {
        return;
    }
    for slot in &SIZES {
        match slot.compare_exchange(0, size, Ordering::Relaxed, Ordering::Relaxed) {
            Ok(_) => return,
            Err(existing) if existing == size => return,
            Err(_) => {}
        }
    }
    OVERFLOW.store(true, Ordering::Relaxed);
}

struct Counting;

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The tests share the counter: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

/// What `f` allocates: the largest single allocation and the sorted distinct sizes of at least
/// [`RECORDED_FROM_BYTES`].
fn allocations_of(f: impl FnOnce()) -> (usize, Vec<usize>) {
    LARGEST.store(0, Ordering::Relaxed);
    SIZES.iter().for_each(|s| s.store(0, Ordering::Relaxed));
    f();
    assert!(
        !OVERFLOW.load(Ordering::Relaxed),
        "too many distinct allocation sizes"
    );
    let mut sizes: Vec<usize> = SIZES
        .iter()
        .map(|s| s.load(Ordering::Relaxed))
        .filter(|&s| s > 0)
        .collect();
    sizes.sort_unstable();
    (LARGEST.load(Ordering::Relaxed), sizes)
}

/// What a PPO update on `envs x 24` random transitions allocates: the largest single allocation of
/// the first update, and [`allocations_of`] the second (the buffers then exist).
fn ppo_update_allocations(envs: usize) -> (usize, (usize, Vec<usize>)) {
    let (od, ad) = (235, 12);
    let small_networks = PpoConfig {
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(od, ad, envs, small_networks);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut fill = |ppo: &mut Ppo| {
        for _ in 0..24 {
            let obs: Vec<f32> = (0..envs * od)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            ppo.act(&obs);
            let rewards: Vec<f32> = (0..envs).map(|_| rng.random_range(-0.1..0.1)).collect();
            ppo.process_env_step(&rewards, &vec![false; envs], &vec![false; envs]);
        }
        let last: Vec<f32> = (0..envs * od)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        ppo.compute_returns(&last);
    };
    fill(&mut ppo);
    let (first, _) = allocations_of(|| {
        ppo.update();
    });
    fill(&mut ppo);
    let second = allocations_of(|| {
        ppo.update();
    });
    println!(
        "PPO update of {} samples: largest allocation {first} B, then {} B; sizes {:?}",
        envs * 24,
        second.0,
        second.1
    );
    (first, second)
}

#[test]
fn a_ppo_update_allocates_nothing_that_grows_with_the_batch() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Mini-batches of 3 and 6 reduction blocks (6,144 and 12,288 rows), so that every block has
    // the same shape at both sizes.
    let (_, small) = ppo_update_allocations(1024);
    let (first, large) = ppo_update_allocations(2048);
    // The first update makes the buffers: a mini-batch's 12,288 observations are 12,288 x 235 x 4 B.
    assert!(first >= 12_288 * 235 * 4, "first {first}");
    // Then what is left (sgemm packing) does not grow with the batch, and is below any buffer of it.
    assert_eq!(small.1, large.1);
    assert!(
        large.0 < 12_288 * 12 * 4,
        "the second update allocated {} B at once",
        large.0
    );
}

/// What a distillation epoch over `rows` random rows in batches of `rows / 4` allocates: the
/// largest single allocation of the first epoch, and [`allocations_of`] the second.
fn distillation_epoch_allocations(rows: usize) -> (usize, (usize, Vec<usize>)) {
    let (od, ad) = (257, 20);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let data = Dataset {
        obs_dim: od,
        act_dim: ad,
        obs: (0..rows * od)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
        act: (0..rows * ad)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
    };
    let idx: Vec<usize> = (0..rows).collect();
    let mut d = Distiller::new(
        od,
        ad,
        DistillConfig {
            batch_size: rows / 4,
            ..DistillConfig::default()
        },
    );
    let (first, _) = allocations_of(|| {
        d.train_epoch(&data, &idx);
    });
    let second = allocations_of(|| {
        d.train_epoch(&data, &idx);
    });
    println!(
        "distillation epoch of {rows} rows: largest allocation {first} B, then {} B; sizes {:?}",
        second.0, second.1
    );
    (first, second)
}

#[test]
fn a_distillation_epoch_allocates_nothing_that_grows_with_the_batch() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Batches of 2 and 4 reduction blocks (4,096 and 8,192 rows).
    let (_, small) = distillation_epoch_allocations(4 * 4_096);
    let (first, large) = distillation_epoch_allocations(4 * 8_192);
    // A batch of 8,192 rows: its first hidden activations are 8,192 x 512 x 4 B.
    assert!(first >= 8_192 * 512 * 4, "first {first}");
    assert_eq!(small.1, large.1);
    assert!(
        large.0 < 8_192 * 512 * 4 / 4,
        "the second epoch allocated {} B at once",
        large.0
    );
}
