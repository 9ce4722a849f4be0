//! The √ξ trap of the Hertz law (docs/collision-solver.md): in time t the solution has
//! half-integer powers of t at first contact and Runge–Kutta loses its
//! order; in the Sundman variables (σ = √ξ, dt/du = σ) the right-hand side
//! is a polynomial and Dormand–Prince keeps order 5. Shown with fixed steps
//! by Richardson ratios E(h)/E(h/2) (2^5 = 32 for order 5), then with the
//! adaptive solver: error ≤ tolerance and work ∝ tolerance^{−1/5}.

use edgas::contact::dynamics::{Dynamics, Formulation, Kernel, Mode, N, XI, XI_DOT};
use edgas::contact::rk::{self, System};
use edgas::contact::{Integrator, NormalLaw, Pair, SolverOptions, hertz_constant, solve_with};
use edgas::material::Material;
use edgas::theory::collision::{ElasticLaw, elastic_orbit, hertz_elastic_time};

fn rubber() -> (Pair, f64) {
    let mat = Material::preset("soft-silicon-rubber").unwrap();
    let pair = Pair::equal(0.1, mat.density).unwrap();
    (pair, hertz_constant(mat.young, mat.poisson, pair.r_eff))
}

fn dynamics(formulation: Formulation, a: f64) -> Dynamics {
    let (pair, rho) = rubber();
    Dynamics {
        m_eff: pair.m_eff,
        inv_m_eff: 1.0 / pair.m_eff,
        l: pair.l,
        radius1: pair.radius1,
        radius2: pair.radius2,
        inertia1: pair.inertia1,
        inertia2: pair.inertia2,
        kernel: Kernel::Hertz { rho, a },
        formulation,
        l_per_mass: 0.0,
        tangential: None,
        mode: Mode::Smooth,
        xi_switch: 0.0,
        xi_switch_out: 0.0,
    }
}

/// ξ̇ after `steps` fixed steps of size `end/steps` from first contact (v = 10 m/s).
fn fixed_step(dy: &Dynamics, end: f64, steps: usize) -> f64 {
    let mut y = [0.0; N];
    y[XI_DOT] = 10.0;
    let h = end / steps as f64;
    let mut k1 = [0.0; N];
    for _ in 0..steps {
        dy.rhs(&y, &mut k1);
        y = rk::step(dy, &y, &k1, h).y1;
    }
    y[XI_DOT]
}

/// Observed orders log2(E(h)/E(h/2)) with E(h) = |y_h − y_{h/2}|.
fn orders(dy: &Dynamics, end: f64) -> Vec<f64> {
    let values: Vec<f64> = [8, 16, 32, 64, 128]
        .iter()
        .map(|&n| fixed_step(dy, end, n))
        .collect();
    let diffs: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    diffs.windows(2).map(|d| (d[0] / d[1]).log2()).collect()
}

#[test]
fn sundman_variables_keep_order_five_and_time_does_not() {
    let (pair, rho) = rubber();
    let tau = hertz_elastic_time(pair.m_eff, rho, 10.0);
    for a in [0.0, 1.5e-4] {
        // Sundman: integrate to u = u_c/2, u_c = 2 √(τ/w) (t ≈ w u²/4 near contact).
        let sundman = orders(&dynamics(Formulation::Sundman, a), (tau / 10.0).sqrt());
        // Time: the same law in t, to t = τ/4.
        let time = orders(&dynamics(Formulation::Time, a), tau / 4.0);
        eprintln!("A = {a}: observed orders, Sundman {sundman:?}, time {time:?}");
        let last_s = *sundman.last().unwrap();
        let last_t = *time.last().unwrap();
        assert!(last_s > 4.5, "A={a}: Sundman orders {sundman:?}");
        assert!(
            last_t < 3.0,
            "A={a}: time-variable orders {time:?} (expected the order loss)"
        );
    }
}

#[test]
fn adaptive_hertz_error_follows_the_tolerance_with_fifth_order_work() {
    // Reference: the orbit quadrature (elastic Hertz, e = 0.5, soft rubber, 10 m/s).
    let (pair, rho) = rubber();
    let mat = Material::preset("soft-silicon-rubber").unwrap();
    let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 0.0).unwrap();
    let (tau, phi) = elastic_orbit(
        ElasticLaw::Hertz { rho_el: rho },
        pair.m_eff,
        pair.l,
        10.0,
        0.5,
        96,
    );
    let mut work = Vec::new();
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        // Dormand–Prince explicitly: this test is about its order 5 (the
        // default integrator is DOP853 since the contact-speed work).
        let out = solve_with(
            &pair,
            &law,
            None,
            10.0,
            0.5,
            &SolverOptions::new(tol, 1_000_000).unwrap(),
            Integrator::DormandPrince54,
        )
        .unwrap();
        let err = ((out.contact_time - tau) / tau)
            .abs()
            .max(((out.rotation - phi) / phi).abs());
        assert!(err < tol, "tol {tol}: error {err}");
        eprintln!("tol {tol:e}: error {err:.2e}, {} steps", out.steps);
        work.push(out.steps as f64);
    }
    // Order 5: steps grow by 100^{1/5} = 2.5 per two decades of tolerance.
    for w in work.windows(2) {
        let growth = w[1] / w[0];
        assert!(growth > 1.8 && growth < 3.5, "steps {work:?}");
    }
    // The first state component is σ = √ξ in these variables.
    let _ = XI;
}

#[test]
fn adaptive_hertz_error_follows_the_tolerance_with_dop853() {
    // Reference: the orbit quadrature (elastic Hertz, e = 0.5, soft rubber,
    // 10 m/s), as above, now with the default DOP853 integrator.
    let (pair, rho) = rubber();
    let mat = Material::preset("soft-silicon-rubber").unwrap();
    let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 0.0).unwrap();
    let (tau, phi) = elastic_orbit(
        ElasticLaw::Hertz { rho_el: rho },
        pair.m_eff,
        pair.l,
        10.0,
        0.5,
        96,
    );
    let mut work = Vec::new();
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let out = solve_with(
            &pair,
            &law,
            None,
            10.0,
            0.5,
            &SolverOptions::new(tol, 1_000_000).unwrap(),
            Integrator::Dop853,
        )
        .unwrap();
        let err = ((out.contact_time - tau) / tau)
            .abs()
            .max(((out.rotation - phi) / phi).abs());
        assert!(err < tol, "tol {tol}: error {err}");
        eprintln!("tol {tol:e}: error {err:.2e}, {} steps", out.steps);
        work.push(out.steps as f64);
    }
    // Order 8 (the Sundman variables keep it too): steps grow by at most
    // 100^{1/8} ≈ 1.78 per two decades asymptotically, below the 2.5 of
    // order 5; more than 1, since the work does grow.
    for w in work.windows(2) {
        let growth = w[1] / w[0];
        assert!(growth > 1.0 && growth < 2.2, "steps {work:?}");
    }
}
