//! The stop flag (for SIGINT/SIGTERM handlers): a raised flag ends the run
//! cleanly with a last sample, and the observers see every sample.

mod support;

use std::sync::atomic::AtomicBool;

use edgas::engine::{ConstantRestitution, Engine, Observer, RunPlan, Snapshot, StopAt, StopReason};
use support::engine::{UnitGas, run_observed, storm};

struct Times(Vec<(f64, u64)>);

impl Observer for Times {
    fn observe(&mut self, s: &Snapshot) -> edgas::Result<()> {
        self.0.push((s.time, s.counters.collisions));
        Ok(())
    }
}

fn gas() -> Engine<ConstantRestitution> {
    let (n, phi) = (2000usize, 0.1);
    UnitGas::new(n, phi).seed(8).storm(storm(1.0)).elastic()
}

#[test]
fn raised_stop_flag_ends_the_run_cleanly() {
    let mut engine = gas();
    let stop = AtomicBool::new(true);
    let mut times = Times(Vec::new());
    let plan = RunPlan {
        stop: StopAt::Collisions(1_000_000),
        samples: 10,
    };
    let report = engine
        .run(&plan, &mut [&mut times], Some(&stop), &mut |_| {})
        .unwrap();
    assert_eq!(report.stop, StopReason::Interrupted);
    // polled every 4096 events: stops within the first poll
    assert!(
        report.counters.events <= 4096,
        "{} events",
        report.counters.events
    );
    // t = 0 and the state at the interruption
    assert_eq!(times.0.len(), 2);
    assert_eq!(times.0[1].0, report.final_time);
}

#[test]
fn samples_are_equally_spaced_in_collisions_and_include_both_ends() {
    let mut engine = gas();
    let mut times = Times(Vec::new());
    run_observed(
        &mut engine,
        StopAt::Collisions(10_000),
        11,
        &mut [&mut times],
    );
    let collisions: Vec<u64> = times.0.iter().map(|&(_, c)| c).collect();
    // sample k at the collision that makes the count reach k × 1000
    assert_eq!(collisions, (0..=10).map(|k| k * 1000).collect::<Vec<_>>());
    assert_eq!(times.0[0].0, 0.0);
}

#[test]
fn samples_are_equally_spaced_in_time_for_a_timed_run() {
    let mut engine = gas();
    let mut times = Times(Vec::new());
    run_observed(&mut engine, StopAt::Time(2.0), 5, &mut [&mut times]);
    let t: Vec<f64> = times.0.iter().map(|&(t, _)| t).collect();
    assert_eq!(t, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
}
