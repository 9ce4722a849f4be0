//! Inelastic collapse (ε = 0.3, φ = 0.3, N = 4000): without the TC model a
//! constant-ε gas makes infinitely many collisions in finite time, which the
//! engine must detect (event storm) instead of hanging; with the TC model
//! (Luding & McNamara 1998; t_c = 10⁻⁵ of the initial mean free time) it
//! reaches C = 100.

mod support;

use edgas::engine::{ConstantRestitution, StopAt, StopReason};
use edgas::theory::gas;
use support::engine::{UnitGas, run, storm};

fn collapse_run(tc_in_mean_free_times: f64, target_c: u64) -> (StopReason, u64, u64, f64) {
    let (n, phi, restitution) = (4000usize, 0.3, 0.3);
    let gas_of = UnitGas::new(n, phi).seed(9);
    let box_edge = gas_of.lattice().0.box_edge;
    // initial mean free time 1/ν(T0), Enskog with Carnahan–Starling g2
    let nu0 = gas::enskog_collision_frequency(
        gas::carnahan_starling_g2(phi),
        n as f64 / box_edge.powi(3),
        1.0,
        1.0,
        1.0,
    );
    let mean_free_time = 1.0 / nu0;
    // the documented criterion: > 10⁴ collisions of one particle within one
    // initial mean free time
    let storm = storm(mean_free_time);
    let rule = ConstantRestitution::new(restitution, tc_in_mean_free_times * mean_free_time, n);
    let mut engine = gas_of.storm(storm).engine(rule);
    let report = run(&mut engine, StopAt::Collisions(target_c * n as u64 / 2), 10);
    let c = 2.0 * report.counters.collisions as f64 / n as f64;
    (
        report.stop,
        report.counters.collisions,
        report.counters.tc_collisions,
        c,
    )
}

#[test]
fn tc_model_prevents_inelastic_collapse() {
    let (stop, collisions, tc_collisions, c) = collapse_run(1e-5, 100);
    assert_eq!(stop, StopReason::Completed);
    assert_eq!(collisions, 200_000);
    assert_eq!(c, 100.0);
    // the TC model was what made the difference
    assert!(tc_collisions > 0);
}

#[test]
fn inelastic_collapse_without_tc_stops_with_an_event_storm() {
    // Without TC the collapse comes at a random moment of each realisation
    // (C = 31 to 86 in five seeds of `edgas run`); the run is allowed up to
    // C = 1000 so that the test does not hinge on one realisation.
    let (stop, _, tc_collisions, c) = collapse_run(0.0, 1000);
    assert!(
        matches!(stop, StopReason::EventStorm { collisions_in_window, .. } if collisions_in_window > 10_000),
        "{stop:?}"
    );
    assert_eq!(tc_collisions, 0);
    assert!(c < 1000.0);
    eprintln!("event storm at C = {c}");
}
