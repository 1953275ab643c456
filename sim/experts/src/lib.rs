//! The simulator's privileged, model-based experts (`docs/architecture.md`, "Experts, then
//! learners"): they read the true state of the world and write the teachers' actions, so that a
//! network can be cloned from them.
//!
//! - [`wheeled`]: the analytic wheeled driver;
//! - [`walking`]: the walking expert (standing balance, a trot with footholds on the height map, the
//!   push near steps).

pub mod walking;
pub mod wheeled;
