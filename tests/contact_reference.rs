//! Damped and frictional collisions against a second, independent
//! formulation: Cartesian relative coordinates (x, y, vx, vy) plus spins and
//! the tangential spring, integrated by classical fixed-step RK4 (graded
//! steps h = 0.002 t near first contact for the Hertz law, whose force is
//! ∝ ξ^{1/2} there), with events located by bisection of a re-taken RK4
//! step. It shares only the force laws with the solver, not its
//! variables, integrator, error control, event location or initial-mode rule.

mod support;

use edgas::contact::{
    Friction, FrictionCap, NormalLaw, Pair, SolverOptions, hertz_constant, solve,
};
use edgas::material::Material;
use std::f64::consts::PI;

#[derive(Clone, Copy)]
enum Law {
    Dashpot { k: f64, g: f64 },
    Hertz { rho: f64, a: f64 },
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Mode {
    Stick,
    Slip(f64),
    Spring,
    Cap(f64),
    Smooth,
}

struct Reference {
    m: f64,
    l: f64,
    r1: f64,
    r2: f64,
    i1: f64,
    i2: f64,
    law: Law,
    friction: Option<(f64, f64, bool)>,
}

type State = [f64; 7]; // x − l, y, vx, vy, ω1, ω2, ζ

struct Local {
    xi: f64,
    xi_dot: f64,
    fn_: f64,
    vt: f64,
    vtan: f64,
    r: f64,
}

impl Reference {
    fn local(&self, s: &State) -> (Local, [f64; 2], [f64; 2]) {
        // s[0] is x − l (displacement from the first-contact position), so
        // that ξ = l − r = −(2 l s0 + s0² + s1²)/(l + r) has no cancellation
        // at grazing incidence, where ξ/l ~ 1e-5.
        let x = self.l + s[0];
        let r = x.hypot(s[1]);
        let n = [x / r, s[1] / r];
        let t = [-n[1], n[0]];
        let xi = -(2.0 * self.l * s[0] + s[0] * s[0] + s[1] * s[1]) / (self.l + r);
        let xi_dot = -(s[2] * n[0] + s[3] * n[1]);
        let fn_ = match self.law {
            Law::Dashpot { k, g } => k * xi + g * xi_dot,
            Law::Hertz { rho, a } => rho * xi.max(0.0).sqrt() * (xi + a * xi_dot),
        };
        let vtan = s[2] * t[0] + s[3] * t[1];
        let vt = vtan - (self.r1 - xi / 2.0) * s[4] - (self.r2 - xi / 2.0) * s[5];
        (
            Local {
                xi,
                xi_dot,
                fn_,
                vt,
                vtan,
                r,
            },
            n,
            t,
        )
    }

    fn ft(&self, s: &State, loc: &Local, mode: Mode) -> f64 {
        let Some((kt, mu, _)) = self.friction else {
            return 0.0;
        };
        match mode {
            Mode::Stick | Mode::Spring => -kt * s[6],
            Mode::Slip(d) => -d * mu * loc.fn_,
            Mode::Cap(d) => -d * mu * (self.m * loc.vtan * loc.vtan / loc.r + loc.fn_),
            Mode::Smooth => 0.0,
        }
    }

    fn deriv(&self, s: &State, mode: Mode) -> State {
        let (loc, n, t) = self.local(s);
        let ft = self.ft(s, &loc, mode);
        let mut d = [0.0; 7];
        d[0] = s[2];
        d[1] = s[3];
        d[2] = (loc.fn_ * n[0] + ft * t[0]) / self.m;
        d[3] = (loc.fn_ * n[1] + ft * t[1]) / self.m;
        d[4] = -(self.r1 - loc.xi / 2.0) * ft / self.i1;
        d[5] = -(self.r2 - loc.xi / 2.0) * ft / self.i2;
        d[6] = if matches!(mode, Mode::Slip(_)) {
            0.0
        } else {
            loc.vt
        };
        d
    }

    fn rk4(&self, s: &State, h: f64, mode: Mode) -> State {
        let add = |a: &State, b: &State, c: f64| {
            let mut o = *a;
            for i in 0..7 {
                o[i] += c * b[i];
            }
            o
        };
        let k1 = self.deriv(s, mode);
        let k2 = self.deriv(&add(s, &k1, h / 2.0), mode);
        let k3 = self.deriv(&add(s, &k2, h / 2.0), mode);
        let k4 = self.deriv(&add(s, &k3, h), mode);
        let mut o = *s;
        for i in 0..7 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        o
    }

    /// dF_n/dt along the motion (chain rule of the force law).
    fn fn_rate(&self, s: &State, mode: Mode) -> f64 {
        let (loc, n, _) = self.local(s);
        let d = self.deriv(s, mode);
        let r_ddot = d[2] * n[0] + d[3] * n[1] + loc.vtan * loc.vtan / loc.r;
        let xi_ddot = -r_ddot;
        match self.law {
            Law::Dashpot { k, g } => k * loc.xi_dot + g * xi_ddot,
            Law::Hertz { rho, a } => {
                let q = loc.xi.sqrt();
                rho * (1.5 * q * loc.xi_dot
                    + a * (loc.xi_dot * loc.xi_dot / (2.0 * q) + q * xi_ddot))
            }
        }
    }

    /// [end, switch] event functions, each firing on > 0 → ≤ 0.
    fn events(&self, s: &State, mode: Mode) -> [f64; 2] {
        let (loc, _, _) = self.local(s);
        let end = if loc.xi_dot < 0.0 {
            loc.fn_
        } else {
            f64::INFINITY
        };
        let switch = match (mode, self.friction) {
            (Mode::Smooth, _) | (_, None) => f64::INFINITY,
            (Mode::Stick, Some((kt, mu, _))) => mu * loc.fn_ - kt * s[6].abs(),
            (Mode::Slip(d), Some((kt, mu, _))) => d * kt * loc.vt - mu * self.fn_rate(s, mode),
            (Mode::Spring, Some((kt, mu, _))) => {
                mu * (self.m * loc.vtan * loc.vtan / loc.r + loc.fn_) - kt * s[6].abs()
            }
            (Mode::Cap(d), Some((kt, mu, _))) => {
                kt * d * s[6] - mu * (self.m * loc.vtan * loc.vtan / loc.r + loc.fn_)
            }
        };
        [end, switch]
    }

    /// Integrate; returns (τ, end state, number of switches).
    fn run(&self, v: f64, e: f64, tau_est: f64) -> (f64, State, u32) {
        let w = v * (1.0 - e * e).sqrt();
        let mut s: State = [0.0, 0.0, -w, e * v, 0.0, 0.0, 0.0];
        let hertz = matches!(self.law, Law::Hertz { .. });
        let h_max = tau_est / 40_000.0;
        let h0 = if hertz { 1e-12 * tau_est } else { h_max };
        let mut mode = match self.friction {
            None => Mode::Smooth,
            Some((_, _, true)) => Mode::Spring,
            Some(_) => Mode::Stick,
        };
        // Initial branch by trial: if one tiny step in the sticking/spring
        // branch already violates the cap, the contact starts sliding.
        if self.friction.is_some() {
            let trial = self.rk4(&s, h0.min(1e-9 * tau_est), mode);
            if self.events(&trial, mode)[1] < 0.0 {
                mode = match mode {
                    Mode::Stick => Mode::Slip(trial[6].signum()),
                    _ => Mode::Cap(trial[6].signum()),
                };
            }
        }
        let mut t: f64 = 0.0;
        let mut switches = 0;
        let mut g0 = self.events(&s, mode);
        loop {
            let h = if hertz {
                (0.002 * t).clamp(h0, h_max)
            } else {
                h_max
            };
            let s1 = self.rk4(&s, h, mode);
            let g1 = self.events(&s1, mode);
            let fired: Vec<usize> = (0..2).filter(|&i| g0[i] > 0.0 && g1[i] <= 0.0).collect();
            if fired.is_empty() {
                s = s1;
                t += h;
                g0 = g1;
                assert!(t < 100.0 * tau_est, "reference: contact did not end");
                continue;
            }
            // Bisection on the step fraction for the earliest event.
            let mut best = (1.0, fired[0]);
            for &i in &fired {
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.events(&self.rk4(&s, mid * h, mode), mode)[i] > 0.0 {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                if hi < best.0 {
                    best = (hi, i);
                }
            }
            s = self.rk4(&s, best.0 * h, mode);
            t += best.0 * h;
            if best.1 == 0 {
                return (t, s, switches);
            }
            switches += 1;
            let Some((kt, mu, _)) = self.friction else {
                unreachable!()
            };
            let (loc, _, _) = self.local(&s);
            mode = match mode {
                Mode::Stick => Mode::Slip(s[6].signum()),
                Mode::Slip(d) => {
                    s[6] = d * mu * loc.fn_ / kt;
                    Mode::Stick
                }
                Mode::Spring => Mode::Cap(s[6].signum()),
                Mode::Cap(_) => Mode::Spring,
                Mode::Smooth => Mode::Smooth,
            };
            g0 = self.events(&s, mode);
        }
    }
}

struct Case {
    label: String,
    pair: Pair,
    law: NormalLaw,
    friction: Option<Friction>,
    v: f64,
    e: f64,
}

fn reference_of(case: &Case) -> Reference {
    let p = case.pair;
    let law = match case.law {
        NormalLaw::LinearDashpot { stiffness, damping } => Law::Dashpot {
            k: stiffness,
            g: damping,
        },
        NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } => Law::Hertz {
            rho: hertz_constant(young, poisson, p.r_eff),
            a: 1.5 * dissipation,
        },
    };
    Reference {
        m: p.m_eff,
        l: p.l,
        r1: p.radius1,
        r2: p.radius2,
        i1: p.inertia1,
        i2: p.inertia2,
        law,
        friction: case
            .friction
            .map(|f| (f.stiffness, f.coefficient, f.cap == FrictionCap::Paper)),
    }
}

/// Contact-time estimate for the reference step size: the elastic central
/// time (Eq. 22 / Hertz) or the grazing chord time 2 l w / v², if shorter.
fn tau_estimate(case: &Case) -> f64 {
    let p = case.pair;
    let w = case.v * (1.0 - case.e * case.e).sqrt();
    let central = match case.law {
        NormalLaw::LinearDashpot { stiffness, .. } => PI * (p.m_eff / stiffness).sqrt(),
        NormalLaw::Viscoelastic { young, poisson, .. } => {
            3.2180655 * (p.m_eff / hertz_constant(young, poisson, p.r_eff)).powf(0.4) * w.powf(-0.2)
        }
    };
    central.min(2.0 * p.l * w / (case.v * case.v))
}

/// Compare solver and reference; returns the number of friction switches.
fn compare(case: &Case) -> u64 {
    compare_at(case, 1e-10)
}

/// Compare at solver tolerance `tol`; every outcome must be within `tol`.
fn compare_at(case: &Case, tol: f64) -> u64 {
    let options = SolverOptions::new(tol, 1_000_000).unwrap();
    let out = solve(
        &case.pair,
        &case.law,
        case.friction.as_ref(),
        case.v,
        case.e,
        &options,
    )
    .unwrap();
    let rf = reference_of(case);
    let (tau, s, switches) = rf.run(case.v, case.e, tau_estimate(case));
    let (v, e, l) = (case.v, case.e, case.pair.l);
    let w = v * (1.0 - e * e).sqrt();
    let x = l + s[0];
    let r = x.hypot(s[1]);
    let r_dot = (x * s[2] + s[1] * s[3]) / r;
    let phi = s[1].atan2(x);
    // Free flight to |r| = l: |r + g t|² = l², r² − l² = −ξ (l + r) without cancellation.
    let xi = -(2.0 * l * s[0] + s[0] * s[0] + s[1] * s[1]) / (l + r);
    let (gg, rg) = (s[2] * s[2] + s[3] * s[3], x * s[2] + s[1] * s[3]);
    let gap = xi * (l + r);
    let flight = if gap > 0.0 {
        gap / (rg + (rg * rg + gg * gap).sqrt())
    } else {
        0.0
    };
    let release = (s[1] + s[3] * flight).atan2(x + s[2] * flight);
    let label = &case.label;
    let close = |name: &str, a: f64, b: f64, scale: f64| {
        // The solver's claim: `tol` relative on every outcome (1e-10 by
        // default). Differences seen while writing this test were ≤ 1.3e-11
        // at 1e-10, so the bound tests the solver, not the reference.
        assert!(
            (a - b).abs() <= tol * scale,
            "{label} tol {tol:e}: {name} solver {a} vs reference {b} (diff {:.2e})",
            (a - b).abs() / scale
        );
    };
    close("τ", out.contact_time, tau, tau);
    close("φ′", out.rotation, phi, phi.abs().max(1e-300));
    close("ε_n", out.eps_n, r_dot / w, 1.0);
    close("ε_n^HS", out.eps_n_hs, s[2] / w, 1.0);
    close("r′/l", out.separation, r / l, 1.0);
    close("energy", out.energy_ratio, gg / (v * v), 1.0);
    close("g′·n0", out.out_normal, s[2] / v, 1.0);
    close("g′·t0", out.out_tangential, s[3] / v, 1.0);
    close("τ*", out.release_time, tau + flight, tau + flight);
    close(
        "φ*",
        out.release_rotation,
        release,
        release.abs().max(1e-300),
    );
    if case.friction.is_some() {
        close("ω1", out.spin1, s[4], v / case.pair.radius1);
        close("ω2", out.spin2, s[5], v / case.pair.radius2);
        assert_eq!(out.friction_switches, switches as u64, "{label}: switches");
    }
    out.friction_switches
}

fn fig4(damping: f64) -> (Pair, NormalLaw) {
    (support::fig4_pair(), support::fig4_law(damping))
}

#[test]
fn damped_dashpot_matches_cartesian_reference() {
    // Fig. 4 (γ = 1000 kg/s) over e, near-critical (γ = 0.99 γ_c, γ_c = 2√(k m_eff)
    // = 1197 kg/s) and over-damped (γ = 3000 kg/s).
    let (pair, _) = fig4(0.0);
    let critical = 2.0 * (1.5e5 * pair.m_eff).sqrt();
    for (gamma, es) in [
        (1000.0, vec![0.0, 0.3, 0.9, 0.999, 0.99999]),
        (0.99 * critical, vec![0.5, 0.95]),
        (3000.0, vec![0.5, 0.99]),
    ] {
        for e in es {
            let (pair, law) = fig4(gamma);
            compare(&Case {
                label: format!("dashpot γ={gamma:.0} e={e}"),
                pair,
                law,
                friction: None,
                v: 10.0,
                e,
            });
        }
    }
}

#[test]
fn damped_hertz_matches_cartesian_reference_for_rubber_and_iron() {
    // Soft silicon rubber with A = 1e-4 s (Fig. 8); iron with A = 2e-7 s.
    for (name, a, es) in [
        (
            "soft-silicon-rubber",
            1e-4,
            vec![0.0, 0.3, 0.9, 0.999, 0.99999],
        ),
        ("iron", 2e-7, vec![0.5, 0.99]),
    ] {
        let mat = Material::preset(name).unwrap();
        for e in es {
            let pair = Pair::equal(0.1, mat.density).unwrap();
            let law = NormalLaw::viscoelastic(mat.young, mat.poisson, a).unwrap();
            compare(&Case {
                label: format!("{name} e={e}"),
                pair,
                law,
                friction: None,
                v: 10.0,
                e,
            });
        }
    }
}

#[test]
fn unequal_damped_spheres_match_cartesian_reference() {
    let pair = Pair::new(0.3, 0.01, 2000.0, 8000.0).unwrap();
    let law = NormalLaw::linear_dashpot(2e4, 5.0).unwrap();
    compare(&Case {
        label: "unequal dashpot".into(),
        pair,
        law,
        friction: None,
        v: 5.0,
        e: 0.7,
    });
    let mat = Material::preset("nylon").unwrap();
    let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 1e-5).unwrap();
    compare(&Case {
        label: "unequal hertz".into(),
        pair,
        law,
        friction: None,
        v: 5.0,
        e: 0.7,
    });
}

#[test]
fn friction_with_stick_and_slip_matches_cartesian_reference() {
    let coulomb = |mu| Some(Friction::new(1e5, mu, FrictionCap::Coulomb).unwrap());
    let paper = |mu| Some(Friction::new(1e5, mu, FrictionCap::Paper).unwrap());
    let (pair, law) = fig4(0.0);
    let (_, damped) = fig4(1000.0);
    let rubber = Material::preset("soft-silicon-rubber").unwrap();
    let rpair = Pair::equal(0.1, rubber.density).unwrap();
    let hertz = NormalLaw::viscoelastic(rubber.young, rubber.poisson, 1e-4).unwrap();
    let hertz_elastic = NormalLaw::viscoelastic(rubber.young, rubber.poisson, 0.0).unwrap();
    let cases = [
        ("dashpot coulomb μ=0.3 e=0.5", pair, law, coulomb(0.3), 0.5),
        ("dashpot coulomb μ=0.3 e=0.9", pair, law, coulomb(0.3), 0.9),
        (
            "damped dashpot coulomb μ=0.1 e=0.7",
            pair,
            damped,
            coulomb(0.1),
            0.7,
        ),
        ("hertz coulomb μ=0.5 e=0.7", rpair, hertz, coulomb(0.5), 0.7),
        (
            "elastic hertz coulomb μ=0.5 e=0.5 (starts sliding)",
            rpair,
            hertz_elastic,
            coulomb(0.5),
            0.5,
        ),
        (
            "dashpot paper μ=1e8 e=0.8 (Fig. 10)",
            pair,
            law,
            paper(1e8),
            0.8,
        ),
        ("dashpot paper μ=0.3 e=0.6", pair, law, paper(0.3), 0.6),
        // Central: no tangential motion, and the paper's cap μ F_n vanishes
        // together with F_n at the end (two events at one root).
        ("dashpot paper μ=1e8 e=0", pair, law, paper(1e8), 0.0),
        ("dashpot coulomb μ=0.3 e=0", pair, law, coulomb(0.3), 0.0),
        (
            "hertz paper μ=1e8 e=0",
            rpair,
            hertz_elastic,
            paper(1e8),
            0.0,
        ),
    ];
    let mut slid = 0;
    for (label, pair, law, friction, e) in cases {
        let switches = compare(&Case {
            label: label.into(),
            pair,
            law,
            friction,
            v: 10.0,
            e,
        });
        if switches > 0 {
            slid += 1;
        }
    }
    // Most cases have both sticking and sliding phases.
    assert!(slid >= 4, "only {slid} cases switched");
}

#[test]
fn loose_tolerances_keep_their_promise() {
    // The error of every outcome stays below the tolerance asked for, also
    // where few, long steps straddle several events (damped Hertz: change of
    // variables and end of contact in one step).
    let rubber = Material::preset("soft-silicon-rubber").unwrap();
    let rpair = Pair::equal(0.1, rubber.density).unwrap();
    let hertz = NormalLaw::viscoelastic(rubber.young, rubber.poisson, 1e-4).unwrap();
    let (pair, dashpot) = fig4(1000.0);
    for tol in [1e-4, 1e-6, 1e-8] {
        for e in [0.0, 0.5, 0.9, 0.99, 0.999] {
            compare_at(
                &Case {
                    label: format!("hertz e={e}"),
                    pair: rpair,
                    law: hertz,
                    friction: None,
                    v: 10.0,
                    e,
                },
                tol,
            );
            compare_at(
                &Case {
                    label: format!("dashpot e={e}"),
                    pair,
                    law: dashpot,
                    friction: None,
                    v: 10.0,
                    e,
                },
                tol,
            );
        }
    }
    // Friction: stick/slip and spring/cap switches located at loose tolerances.
    let elastic = support::fig4_law(0.0);
    for tol in [1e-6, 1e-8] {
        for (label, p, law, cap, mu, e) in [
            (
                "dashpot coulomb",
                pair,
                elastic,
                FrictionCap::Coulomb,
                0.3,
                0.5,
            ),
            (
                "hertz coulomb",
                rpair,
                hertz,
                FrictionCap::Coulomb,
                0.5,
                0.7,
            ),
            ("dashpot paper", pair, elastic, FrictionCap::Paper, 0.3, 0.6),
        ] {
            let friction = Some(Friction::new(1e5, mu, cap).unwrap());
            compare_at(
                &Case {
                    label: label.into(),
                    pair: p,
                    law,
                    friction,
                    v: 10.0,
                    e,
                },
                tol,
            );
        }
    }
}
