//! The simulator's privileged, model-based experts (ARCHITECTURE 7, "Experts, then
//! learners"): they read the true state of the world and write the teachers' actions, so that a
//! network can be cloned from them.
//!
//! - [`wheeled`]: the analytic wheeled driver ([`wheeled::AnalyticDriver`]);
//! - [`walking`]: the walking expert (standing balance, a trot with footholds on the height map, the
//!   push near steps; [`walking::WalkingExperts`] for a `VecEnv`);
//!
//! both behind one [`Labeller`].

mod labeller;
pub mod walking;
pub mod wheeled;

pub use labeller::Labeller;
