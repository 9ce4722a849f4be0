//! The equations of motion of the relative coordinate in polar variables
//! (Eq. 6 for smooth spheres, Eq. 28 with friction), written as an
//! autonomous first-order system in one of two formulations:
//!
//! - [`Formulation::Time`] (linear dashpot): independent variable t, first
//!   state component ξ.
//! - [`Formulation::Sundman`] (Hertz): first state component σ = √ξ and the
//!   independent variable u with dt/du = σ. Near first contact ξ ≈ w t, so
//!   σ ∝ u and t ∝ u²; the half-integer powers of t in the Hertz solution
//!   (ξ^{1/2} damping, ξ^{3/2} force) become integer powers of u and the
//!   right-hand side is a polynomial in σ: the integrator keeps its order
//!   (tested in `tests/contact_hertz_order.rs`). The solver uses these
//!   variables only while ξ is small (near first contact, and near a release
//!   at ξ → 0) and changes to the time formulation in between, where ξ is
//!   smooth in t and fewer steps are needed (`Dynamics::xi_switch`,
//!   `Dynamics::xi_switch_out`).
//!
//! State layout: ξ or σ, ξ̇ (m/s), t (s), φ (rad), then, with friction only
//! (`N = 8`), φ̇ (rad/s), ω1, ω2 (rad/s, along ê_L), ζ (m, Eq. 32). Smooth
//! spheres use the first `SMOOTH = 4` components (φ̇ follows from L, Eq. 14).

use super::law::FrictionCap;
use super::rk::System;

pub const N: usize = 8;
/// State length for smooth spheres.
pub const SMOOTH: usize = 4;
pub const XI: usize = 0;
pub const XI_DOT: usize = 1;
pub const TIME: usize = 2;
pub const PHI: usize = 3;
pub const PHI_DOT: usize = 4;
pub const SPIN1: usize = 5;
pub const SPIN2: usize = 6;
pub const ZETA: usize = 7;

/// How the state is parametrised (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Formulation {
    Time,
    Sundman,
}

/// The normal force kernel in plain numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// Eq. 21: F_n = k ξ + γ ξ̇ (ξ̇ = −ṙ).
    Dashpot { k: f64, gamma: f64 },
    /// Eq. 24: F_n = ρ_el σ (σ² + a ξ̇), σ = √ξ, a = 3A/2.
    Hertz { rho: f64, a: f64 },
}

/// The friction state machine of Eq. 31: which branch of the force applies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// No tangential force.
    Smooth,
    /// Coulomb cap, sticking: F_t = −k_t ζ, ζ̇ = v_t.
    Stick,
    /// Coulomb cap, sliding in direction `s` = ±1: F_t = −s μ F_n, spring
    /// truncated to ζ = s μ F_n / k_t.
    Slip(f64),
    /// Paper cap, spring branch: F_t = −k_t ζ, ζ̇ = v_t.
    Spring,
    /// Paper cap, capped branch: F_t = −s μ (m_eff r φ̇² + F_n), ζ̇ = v_t.
    Cap(f64),
}

/// Tangential law in plain numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentialKernel {
    pub kt: f64,
    pub mu: f64,
    pub cap: FrictionCap,
}

/// One collision's equations of motion.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics {
    pub m_eff: f64,
    /// 1/m_eff (1/kg), to multiply instead of divide in the right-hand side.
    pub inv_m_eff: f64,
    pub l: f64,
    pub radius1: f64,
    pub radius2: f64,
    pub inertia1: f64,
    pub inertia2: f64,
    pub kernel: Kernel,
    pub formulation: Formulation,
    /// L / m_eff = v d (m²/s), Eq. 13; used for φ̇ of smooth spheres (Eq. 14).
    pub l_per_mass: f64,
    pub tangential: Option<TangentialKernel>,
    pub mode: Mode,
    /// Hertz law only: the overlap (m) above which the time formulation is
    /// used and below which the Sundman one (0: Sundman throughout).
    pub xi_switch: f64,
    /// Hertz law only: the overlap (m) below which the Sundman formulation
    /// is resumed on the way out (ξ̇ < 0); ≥ `xi_switch`.
    pub xi_switch_out: f64,
}

/// Quantities derived from one state.
#[derive(Clone, Copy, Debug)]
pub struct Local {
    pub xi: f64,
    pub xi_dot: f64,
    pub r: f64,
    pub phi_dot: f64,
    pub normal_force: f64,
    pub tangential_force: f64,
    pub tangential_velocity: f64,
    /// ξ̈ (m/s²).
    pub xi_ddot: f64,
}

/// Component `i` of a state, 0 if the state is shorter (smooth spheres).
#[inline]
pub fn at<const M: usize>(y: &[f64; M], i: usize) -> f64 {
    if i < M { y[i] } else { 0.0 }
}

impl Dynamics {
    /// Overlap ξ (m) of a state.
    pub fn overlap<const M: usize>(&self, y: &[f64; M]) -> f64 {
        match self.formulation {
            Formulation::Time => y[XI],
            Formulation::Sundman => y[XI] * y[XI],
        }
    }

    /// Normal force F_n (N), positive repulsive.
    pub fn normal_force<const M: usize>(&self, y: &[f64; M]) -> f64 {
        match self.kernel {
            Kernel::Dashpot { k, gamma } => k * self.overlap(y) + gamma * y[XI_DOT],
            Kernel::Hertz { rho, a } => {
                let s = match self.formulation {
                    Formulation::Sundman => y[XI],
                    Formulation::Time => y[XI].max(0.0).sqrt(),
                };
                rho * s * (s * s + a * y[XI_DOT])
            }
        }
    }

    /// φ̇ (rad/s): from L for smooth spheres (Eq. 14), else the state.
    pub fn phi_dot<const M: usize>(&self, y: &[f64; M], r: f64) -> f64 {
        if self.tangential.is_none() {
            self.l_per_mass / (r * r)
        } else {
            at(y, PHI_DOT)
        }
    }

    /// Everything the right-hand side and the events need.
    pub fn local<const M: usize>(&self, y: &[f64; M]) -> Local {
        let xi = self.overlap(y);
        let xi_dot = y[XI_DOT];
        let r = self.l - xi;
        let phi_dot = self.phi_dot(y, r);
        let normal_force = self.normal_force(y);
        let arm1 = self.radius1 - 0.5 * xi;
        let arm2 = self.radius2 - 0.5 * xi;
        let tangential_velocity = r * phi_dot - arm1 * at(y, SPIN1) - arm2 * at(y, SPIN2);
        let tangential_force = match (self.mode, self.tangential) {
            (Mode::Smooth, _) | (_, None) => 0.0,
            (Mode::Stick | Mode::Spring, Some(t)) => -t.kt * at(y, ZETA),
            (Mode::Slip(s), Some(t)) => -s * t.mu * normal_force,
            (Mode::Cap(s), Some(t)) => {
                -s * t.mu * (self.m_eff * r * phi_dot * phi_dot + normal_force)
            }
        };
        let xi_ddot = -(r * phi_dot * phi_dot + normal_force * self.inv_m_eff);
        Local {
            xi,
            xi_dot,
            r,
            phi_dot,
            normal_force,
            tangential_force,
            tangential_velocity,
            xi_ddot,
        }
    }

    /// dF_n/dt (N/s) along the motion (for the Coulomb slip → stick event).
    pub fn normal_force_rate<const M: usize>(&self, y: &[f64; M], loc: &Local) -> f64 {
        match self.kernel {
            Kernel::Dashpot { k, gamma } => k * loc.xi_dot + gamma * loc.xi_ddot,
            Kernel::Hertz { rho, a } => {
                let s = loc.xi.max(0.0).sqrt();
                let _ = y;
                if a > 0.0 && s <= 0.0 {
                    return f64::INFINITY;
                }
                let damping = if a > 0.0 {
                    a * (loc.xi_dot * loc.xi_dot / (2.0 * s) + s * loc.xi_ddot)
                } else {
                    0.0
                };
                rho * (1.5 * s * loc.xi_dot + damping)
            }
        }
    }
}

impl Dynamics {
    /// The right-hand side of Eq. 6 (no friction): only ξ, ξ̇, t, φ move.
    #[inline]
    fn smooth_rhs<const M: usize>(&self, y: &[f64; M], dy: &mut [f64; M]) {
        let xi_dot = y[XI_DOT];
        let (xi, factor, first) = match self.formulation {
            Formulation::Time => (y[XI], 1.0, xi_dot),
            Formulation::Sundman => (y[XI] * y[XI], y[XI], 0.5 * xi_dot),
        };
        let force = match self.kernel {
            Kernel::Dashpot { k, gamma } => k * xi + gamma * xi_dot,
            Kernel::Hertz { rho, a } => {
                let s = match self.formulation {
                    Formulation::Sundman => y[XI],
                    Formulation::Time => xi.max(0.0).sqrt(),
                };
                rho * s * (s * s + a * xi_dot)
            }
        };
        let r = self.l - xi;
        let inv_r2 = 1.0 / (r * r);
        let phi_dot = self.l_per_mass * inv_r2;
        *dy = [0.0; M];
        dy[XI] = first;
        dy[XI_DOT] = -factor * (r * phi_dot * phi_dot + force * self.inv_m_eff);
        dy[TIME] = factor;
        dy[PHI] = factor * phi_dot;
    }
}

impl System<SMOOTH> for Dynamics {
    #[inline]
    fn rhs(&self, y: &[f64; SMOOTH], dy: &mut [f64; SMOOTH]) {
        self.smooth_rhs(y, dy)
    }
}

impl System<N> for Dynamics {
    #[inline]
    fn rhs(&self, y: &[f64; N], dy: &mut [f64; N]) {
        if self.tangential.is_none() {
            return self.smooth_rhs(y, dy);
        }
        let loc = self.local(y);
        let mut dt = [0.0; N];
        dt[XI] = loc.xi_dot;
        dt[XI_DOT] = loc.xi_ddot;
        dt[TIME] = 1.0;
        dt[PHI] = loc.phi_dot;
        if self.tangential.is_some() {
            let ft = loc.tangential_force;
            dt[PHI_DOT] = (2.0 * loc.xi_dot * loc.phi_dot + ft / self.m_eff) / loc.r;
            dt[SPIN1] = -(self.radius1 - 0.5 * loc.xi) * ft / self.inertia1;
            dt[SPIN2] = -(self.radius2 - 0.5 * loc.xi) * ft / self.inertia2;
            dt[ZETA] = match self.mode {
                Mode::Slip(_) | Mode::Smooth => 0.0,
                _ => loc.tangential_velocity,
            };
        }
        match self.formulation {
            Formulation::Time => *dy = dt,
            Formulation::Sundman => {
                let sigma = y[XI];
                for i in 0..N {
                    dy[i] = sigma * dt[i];
                }
                dy[XI] = 0.5 * loc.xi_dot;
            }
        }
    }
}
