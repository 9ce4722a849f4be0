//! One soft-sphere collision, solved exactly.
//!
//! The relative motion of two spheres in polar coordinates (Eq. 6, Eq. 28
//! with friction) is integrated from first contact to the end of contact
//! (Eq. 8: F_n = 0 while ṙ > 0) by an adaptive embedded Runge–Kutta pair
//! (DOP853 by default, Dormand–Prince 5(4) on request) with dense output
//! and located events ([`rk`], [`dop853`], [`events`]); the free flight
//! back to r = l is closed-form ([`outcome`]). Pure functions of plain numbers,
//! no allocation per call.
//!
//! - [`pair`]: the two spheres and derived constants.
//! - [`law`]: normal laws (Eq. 21, 24–25), friction (Eq. 31–33), options.
//! - [`dynamics`]: the right-hand side in the two formulations.
//! - [`solver`]: [`solve`], the driver.

pub mod crossing;
pub mod dop853;
pub mod dynamics;
pub mod events;
pub mod law;
pub mod outcome;
pub mod pair;
pub mod rk;
pub mod solver;

pub use crossing::eps_hs_zero_crossing;
pub use law::{Friction, FrictionCap, NormalLaw, SolverOptions, hertz_constant};
pub use outcome::Outcome;
pub use pair::Pair;
pub use rk::Integrator;
pub use solver::{solve, solve_with};
