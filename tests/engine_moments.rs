//! The engine's running velocity sums (`observe::VelocitySums`) against the
//! moments from scratch (`observe::measure` of the booked velocities, the
//! reference), in cooling gases under the constant rule (ε = 0.8) and the
//! geometric rule (the seed's Fig. 4 dashpot); light samples against full
//! ones; and runs whose trajectory does not depend on their number of
//! samples.

mod support;

use edgas::engine::{
    CollisionRule, ConstantRestitution, Engine, GeometricRule, Observer, Snapshot, StopAt,
    SystemGeometry,
};
use edgas::observe::{Moments, TimeSeries};
use glam::DVec3;
use rand::SeedableRng;
use support::engine::{NO_STORM, coarse_rule, run_observed};

const EPS: f64 = f64::EPSILON;

/// A gas of `n` spheres (R = 0.1 m, ρ = 1140 kg/m³, m = 4.78 kg) at
/// packing fraction `phi`, T0 = 60 J, lattice start (seed 5).
fn gas(n: usize, phi: f64) -> (SystemGeometry, Vec<DVec3>, Vec<DVec3>) {
    let pair = support::fig4_pair();
    let sigma = 0.2;
    let box_edge = (n as f64 * std::f64::consts::PI / 6.0 / phi).cbrt() * sigma;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let (positions, velocities) =
        edgas::run::placement::generate(n, sigma, box_edge, pair.mass1, 60.0, &mut rng);
    let geometry = SystemGeometry {
        box_edge,
        diameter: sigma,
        mass: pair.mass1,
    };
    (geometry, positions, velocities)
}

/// The geometric rule of the seed's Fig. 4 dashpot (k = 1.5e5 N/m,
/// γ = 1000 kg/s): a coarse table (6 × 6 nodes per binade, 0.01–100 m/s)
/// and the solver as fallback. Its accuracy does not matter here.
fn dashpot_rule() -> GeometricRule {
    let (pair, law) = support::fig4_dashpot();
    coarse_rule(pair, law, (0.01, 100.0))
}

/// What an observer saw at one sample.
#[derive(Clone, Copy, Debug)]
struct Seen {
    time: f64,
    collisions: u64,
    full: bool,
    moments: Moments,
    running: Moments,
    min_separation: f64,
}

/// Records every sample; wants the particle arrays or not.
struct Watch {
    wants: bool,
    seen: Vec<Seen>,
}

impl Watch {
    fn new(wants: bool) -> Self {
        Watch {
            wants,
            seen: Vec::new(),
        }
    }
}

impl Observer for Watch {
    fn observe(&mut self, s: &Snapshot) -> edgas::Result<()> {
        assert_eq!(s.full, !s.positions.is_empty());
        assert_eq!(
            s.particles,
            if s.full {
                s.velocities.len()
            } else {
                s.particles
            }
        );
        if s.full {
            // the reference: the booked velocities from scratch
            assert_eq!(s.moments, edgas::observe::measure(s.velocities, s.mass));
        } else {
            assert_eq!(s.moments, s.running_moments);
            assert!(s.velocities.is_empty());
        }
        self.seen.push(Seen {
            time: s.time,
            collisions: s.counters.collisions,
            full: s.full,
            moments: s.moments,
            running: s.running_moments,
            min_separation: s.min_separation,
        });
        Ok(())
    }

    fn wants_particles(&self) -> bool {
        self.wants
    }
}

/// The largest sums met so far, of the reference's samples: S₂ = Σ|v|²
/// (m²/s²) and S₄ ≈ Σ|c|⁴ (m⁴/s⁴; the mean velocity is zero up to
/// rounding, so w = v − r ≈ c).
#[derive(Clone, Copy, Default)]
struct Peak {
    s2: f64,
    s4: f64,
}

/// Σ|v|², Σ|c|² (m²/s²) and Σ|c|⁴ (m⁴/s⁴) of N velocities of `mass` (kg)
/// with moments `m`.
fn sums_of(m: &Moments, n: usize, mass: f64) -> (f64, f64, f64) {
    let n = n as f64;
    let c2 = 3.0 * m.temperature / mass;
    (
        2.0 * m.kinetic_energy / mass,
        n * c2,
        n * (1.0 + m.a2) * c2 * c2 / 0.6,
    )
}

impl Peak {
    fn track(&mut self, m: &Moments, n: usize, mass: f64) {
        let (v2, _, c4) = sums_of(m, n, mass);
        self.s2 = self.s2.max(v2);
        self.s4 = self.s4.max(c4);
    }
}

/// Assert that running moments `got` equal `want`, from scratch, of the
/// same N booked velocities of `mass` (kg) up to round-off, after
/// `updates` pair events into the sums since they were built (each a
/// collision or a release: two booked velocities replaced).
///
/// Tolerance: each rounding is at most ε × the magnitude of what it
/// rounds, and no intermediate exceeds the largest magnitude of its sum
/// since the sums were built (`peak`: the gas cools, so these are its
/// early values, sampled). A pair event rounds each sum ≤ 8 times (the
/// four velocities' terms, the three additions forming the change, the
/// addition into the sum), building the sums and `measure` ≤ N times
/// each: a sum is off by ≤ bound × its peak, bound = (2N + 8 updates) ε, a
/// worst-case bound (linear in the number of roundings; the errors
/// actually grow like its square root). Through the formulas (the mean
/// velocity is zero up to rounding, so the algebra's δ terms are far
/// below these):
/// - T = m Σ|c|²/(3N), Σ|c|² = S₂ − |S₁|²/N: ± bound × S₂ peak × m/(3N);
/// - E = m Σ|v|²/2: ± bound × S₂ peak × m/2;
/// - a2 = 0.6 N Σ|c|⁴/(Σ|c|²)² − 1: ± (1 + a2) × bound × (S₄ peak/Σ|c|⁴
///   + 2 S₂ peak/Σ|c|²);
/// - momentum error |Σv|/√(N Σ|v|²): S₁ is off by ≤ bound × Σ|w| ≤
///   bound × √(N S₂ peak), and `measure`'s Σv by ≤ bound × √(N Σ|v|²):
///   ± bound × (√(S₂ peak/Σ|v|²) + 1).
fn assert_round_off(
    got: &Moments,
    want: &Moments,
    (n, mass): (usize, f64),
    updates: u64,
    peak: Peak,
    what: &str,
) {
    let bound = (2.0 * n as f64 + 8.0 * updates as f64) * EPS;
    let (v2, c2, c4) = sums_of(want, n, mass);
    let t_tol = bound * peak.s2 * mass / (3.0 * n as f64);
    let e_tol = bound * peak.s2 * mass / 2.0;
    let a2_tol = (1.0 + want.a2) * bound * (peak.s4 / c4 + 2.0 * peak.s2 / c2);
    let p_tol = bound * ((peak.s2 / v2).sqrt() + 1.0);
    let checks = [
        ("T", got.temperature, want.temperature, t_tol),
        ("E", got.kinetic_energy, want.kinetic_energy, e_tol),
        ("a2", got.a2, want.a2, a2_tol),
        (
            "momentum error",
            got.momentum_error,
            want.momentum_error,
            p_tol,
        ),
    ];
    for (name, a, b, tol) in checks {
        assert!(
            (a - b).abs() <= tol,
            "{what}: {name} running {a} against {b} from scratch (tolerance {tol:e}, {updates} updates)"
        );
    }
}

/// The largest relative difference of T between `got` and `want`.
fn relative_t(got: &Moments, want: &Moments) -> f64 {
    ((got.temperature - want.temperature) / want.temperature).abs()
}

/// Run `engine` for `collisions` with `samples` samples shown to
/// `observers`: final positions, velocities, counters and time.
fn run<R: CollisionRule>(
    engine: &mut Engine<R>,
    collisions: u64,
    samples: usize,
    observers: &mut [&mut dyn Observer],
) -> (Vec<DVec3>, Vec<DVec3>, edgas::engine::Counters, f64) {
    let report = run_observed(engine, StopAt::Collisions(collisions), samples, observers);
    assert_eq!(report.counters.collisions, collisions);
    (
        engine.positions(),
        engine.velocities(),
        report.counters,
        report.final_time,
    )
}

/// Cooling gas of `n` spheres at `phi` under `rule()`, `collisions` in
/// all: (1) full samples at every one of 400 (an observer wants the
/// particles): the running moments before each sample's rebuild equal the
/// moments from scratch to round-off; (2) light samples (a light
/// `TimeSeries`: no rebuild before the last): every row equals the full
/// run's at the same time and collision count to round-off, the last
/// exactly (a full sample from scratch);
/// (3) the same run with 2 samples: final positions, velocities, counters
/// and time bit-identical in all three (samples do not touch the particle
/// state). After each run the engine's running moments equal its moments
/// from scratch (rebuilt at the end).
fn cooling_gas<R: CollisionRule>(
    rule: impl Fn() -> R,
    n: usize,
    phi: f64,
    collisions: u64,
    cooled: f64,
) {
    let (geometry, positions, velocities) = gas(n, phi);
    let mass = geometry.mass;
    let make = || Engine::new(&positions, &velocities, geometry, rule(), NO_STORM).unwrap();

    // (1) every sample full
    let mut engine = make();
    let mut full = Watch::new(true);
    let mut series_full = TimeSeries::default();
    let end_full = run(
        &mut engine,
        collisions,
        400,
        &mut [&mut full, &mut series_full],
    );
    assert!(full.seen.iter().all(|s| s.full));
    assert_eq!(
        engine.moments_from_scratch(),
        full.seen.last().unwrap().moments
    );
    assert_round_off(
        &engine.moments(),
        &engine.moments_from_scratch(),
        (n, mass),
        0,
        {
            let mut p = Peak::default();
            p.track(&engine.moments_from_scratch(), n, mass);
            p
        },
        "rebuilt at the end",
    );
    let mut peak = Peak::default();
    let mut worst_step = 0.0f64;
    for k in 1..full.seen.len() {
        let (before, now) = (full.seen[k - 1], full.seen[k]);
        peak.track(&before.moments, n, mass);
        peak.track(&now.moments, n, mass);
        // rebuilt at the previous sample: drift over one interval
        assert_round_off(
            &now.running,
            &now.moments,
            (n, mass),
            now.collisions - before.collisions,
            peak,
            &format!("full sample {k} (t = {} s)", now.time),
        );
        worst_step = worst_step.max(relative_t(&now.running, &now.moments));
        assert!(now.min_separation >= 1.0 - 1e-9, "overlap at sample {k}");
    }
    let (first, last) = (full.seen[0].moments, full.seen.last().unwrap().moments);
    assert!(
        last.temperature < cooled * first.temperature,
        "the gas cooled: T {} -> {} J",
        first.temperature,
        last.temperature
    );

    // (2) light samples before the last (the first too: the initial state
    // was checked when it was made, and the sums were just built from it)
    let mut engine = make();
    let mut light = Watch::new(false);
    let mut series_light = TimeSeries::light();
    let end_light = run(
        &mut engine,
        collisions,
        400,
        &mut [&mut light, &mut series_light],
    );
    assert_eq!(light.seen.len(), full.seen.len());
    assert!(light.seen.last().unwrap().full);
    assert!(
        light.seen[..light.seen.len() - 1]
            .iter()
            .all(|s| !s.full && s.min_separation.is_nan())
    );
    let mut peak = Peak::default();
    let mut worst_run = 0.0f64;
    for (k, (l, f)) in light.seen.iter().zip(&full.seen).enumerate() {
        assert_eq!((l.time, l.collisions), (f.time, f.collisions));
        peak.track(&f.moments, n, mass);
        if l.full {
            assert_eq!(l.moments, f.moments, "sample {k} is full in both");
        }
        // running since t = 0 (the light run never rebuilt in between)
        assert_round_off(
            &l.running,
            &f.moments,
            (n, mass),
            l.collisions,
            peak,
            &format!("light sample {k} (t = {} s)", l.time),
        );
        worst_run = worst_run.max(relative_t(&l.running, &f.moments));
    }
    // the T(C) rows of the light series: the light snapshots' moments
    // (so, by the above, the full series' rows to round-off), the same
    // times and collision counts
    assert_eq!(series_light.rows.len(), series_full.rows.len());
    for ((l, f), s) in series_light
        .rows
        .iter()
        .zip(&series_full.rows)
        .zip(&light.seen)
    {
        assert_eq!((l.time, l.collisions), (f.time, f.collisions));
        assert_eq!(l.collisions_per_particle, f.collisions_per_particle);
        assert_eq!(
            (l.temperature, l.kinetic_energy, l.momentum_error, l.a2),
            (
                s.moments.temperature,
                s.moments.kinetic_energy,
                s.moments.momentum_error,
                s.moments.a2
            )
        );
    }
    for (f, s) in series_full.rows.iter().zip(&full.seen) {
        assert_eq!(f.temperature, s.moments.temperature);
        assert_eq!(f.min_separation, s.min_separation);
    }

    // (3) two samples
    let mut engine = make();
    let mut two = Watch::new(true);
    let end_two = run(&mut engine, collisions, 2, &mut [&mut two]);
    assert_eq!(two.seen[1].moments, full.seen.last().unwrap().moments);
    for (label, end) in [("light", &end_light), ("2 samples", &end_two)] {
        assert!(end.0 == end_full.0, "{label}: final positions differ");
        assert!(end.1 == end_full.1, "{label}: final velocities differ");
        assert_eq!(end.3.to_bits(), end_full.3.to_bits(), "{label}: final time");
        let c = |x: &edgas::engine::Counters| {
            (
                x.collisions,
                x.events,
                x.crossings,
                x.stale,
                x.contacts,
                x.conflicts,
                x.energy_dissipated.to_bits(),
                x.virial.to_bits(),
            )
        };
        assert_eq!(c(&end.2), c(&end_full.2), "{label}: counters");
    }
    eprintln!(
        "N = {n}, phi = {phi}: T {} -> {} J over {collisions} collisions ({} conflicts); relative T drift: ≤ {worst_step:e} per interval, ≤ {worst_run:e} since t = 0",
        first.temperature, last.temperature, end_full.2.conflicts
    );
}

#[test]
fn running_moments_of_a_cooling_gas_constant_rule() {
    // ε = 0.8: T falls by exp(−(1 − ε²) C/3) ≈ e^−0.12C, three decades
    // over C = 60
    let n = 2000;
    cooling_gas(
        || ConstantRestitution::new(0.8, 0.0, n),
        n,
        0.05,
        60 * n as u64 / 2,
        1e-3,
    );
}

#[test]
fn running_moments_of_a_cooling_gas_geometric_rule() {
    // Fig. 4 dashpot (very dissipative): T falls by ~3 decades over C = 30
    let n = 2000;
    cooling_gas(dashpot_rule, n, 0.05, 30 * n as u64 / 2, 1e-2);
}
