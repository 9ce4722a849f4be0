//! The run-ready rules' per-collision map (src/rule/resolved.rs) against the
//! contact solver and closed forms.

mod support;

use std::sync::Arc;

use edgas::contact::{Pair, SolverOptions, solve};
use edgas::material::ResolvedModel;
use edgas::rule::cache::TableCache;
use edgas::rule::central::CentralRestitution;
use edgas::rule::resolved::{ResolvedRule, RuleContext, RuleSpec, TableSource, resolve};

fn dashpot() -> ResolvedModel {
    // The seed's Fig. 4 dashpot: k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m, ρ = 1140 kg/m³.
    ResolvedModel {
        pair: support::fig4_pair(),
        law: support::fig4_law(1000.0),
        preset: None,
    }
}

fn cache(name: &str) -> TableCache {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    TableCache::at(&dir)
}

#[test]
fn constant_and_central_are_instantaneous_closed_forms() {
    // Reference: g' = g − (1+ε)(g·n0)n0 with g/v = (−√(1−e²), e).
    let rule = ResolvedRule::Constant {
        restitution: 0.7,
        tc: 0.0,
    };
    let o = rule.outgoing(0.6, 3.0).unwrap();
    assert_eq!(o.velocity, [0.7 * 0.8, 0.6]);
    assert_eq!(
        (o.release_normal, o.release_time, o.table_miss),
        ([1.0, 0.0], 0.0, false)
    );
    // Central on the dashpot: speed independent, ε of Schwager & Pöschel (2007)
    // equals a central solver run at any speed (solver accurate to 1e-10).
    let m = dashpot();
    let curve = CentralRestitution::new(&m.pair, &m.law, 10.0, &SolverOptions::default()).unwrap();
    let rule = ResolvedRule::Central {
        curve: Arc::new(curve),
        tc: 0.0,
    };
    let eps = solve(&m.pair, &m.law, None, 2.0, 0.0, &SolverOptions::default())
        .unwrap()
        .eps_n;
    let o = rule.outgoing(0.6, 2.5).unwrap();
    assert!((o.velocity[0] - eps * 0.8).abs() < 1e-9, "{o:?} {eps}");
    assert_eq!(o.velocity[1], 0.6);
}

#[test]
fn geometric_and_normal_only_match_the_solver() {
    let m = dashpot();
    let ctx = RuleContext {
        model: Some(&m),
        // T0 = m s²/2 with thermal relative speed s = 1 m/s → table 2^-10 … 8 m/s.
        temperature: 0.5 * m.pair.mass1,
        mass: m.pair.mass1,
        cache: &cache("rule_resolved_geometric"),
        progress: None,
    };
    let spec = RuleSpec::Geometric {
        table: TableSource::Auto { max_error: 1e-6 },
    };
    let rule = resolve(&spec, &ctx).unwrap();
    let table = rule.table().unwrap().clone();
    assert_eq!(table.speed_range().1, 8.0);
    let stored = table.provenance.max_error;
    assert!(stored <= 1e-6);
    let options = SolverOptions::default();
    for (e, v) in [(0.0, 1.0), (0.5, 0.3), (0.95, 4.0), (0.3, 0.01)] {
        let exact = solve(&m.pair, &m.law, None, v, e, &options).unwrap();
        let o = rule.outgoing(e, v).unwrap();
        assert!(!o.table_miss);
        // Reference: the solver; tolerance: the table's own measured max error
        // of g*/v (off-grid checks), ×2 for points between check points.
        assert!((o.velocity[0] - exact.out_normal).abs() < 2.0 * stored.max(1e-9));
        assert!((o.velocity[1] - exact.out_tangential).abs() < 2.0 * stored.max(1e-9));
        let phi = o.release_normal[1].atan2(o.release_normal[0]);
        assert!(
            (phi - exact.release_rotation).abs() < 1e-4,
            "{phi} {}",
            exact.release_rotation
        );
        assert!((o.release_time / exact.release_time - 1.0).abs() < 1e-4);
    }
    // Above the table: the solver itself, counted as a miss.
    let exact = solve(&m.pair, &m.law, None, 20.0, 0.4, &options).unwrap();
    let o = rule.outgoing(0.4, 20.0).unwrap();
    assert!(o.table_miss);
    assert_eq!(o.velocity, [exact.out_normal, exact.out_tangential]);
    assert_eq!(o.release_time, exact.release_time);
    // Normal-only: ε_n^HS √(1−e²) on the normal part (Eq. 1), tangential unchanged.
    let spec = RuleSpec::NormalOnly {
        table: TableSource::Auto { max_error: 1e-6 },
    };
    let normal_only = resolve(&spec, &ctx).unwrap();
    let (e, v) = (0.8, 2.0);
    let exact = solve(&m.pair, &m.law, None, v, e, &options).unwrap();
    let o = normal_only.outgoing(e, v).unwrap();
    assert!((o.velocity[0] - exact.eps_n_hs * 0.6).abs() < 2.0 * stored);
    assert_eq!(o.velocity[1], e);
    assert_eq!((o.release_normal, o.release_time), ([1.0, 0.0], 0.0));
    // The cache: a second resolve loads the same file (no rebuild).
    let again = resolve(
        &RuleSpec::Geometric {
            table: TableSource::Auto { max_error: 1e-6 },
        },
        &ctx,
    )
    .unwrap();
    assert_eq!(again.table().unwrap().provenance, table.provenance);
}

#[test]
fn central_restitution_word_is_epsilon_at_rms_normal_speed() {
    // Reference: one central solver run at v = 2√(T0/m) (the rms of g·n
    // over Maxwellian collisions: ⟨g²⟩_coll = 8T/m, ⟨1−e²⟩ = 1/2).
    let m = ResolvedModel {
        pair: Pair::equal(0.01, 1000.0).unwrap(),
        law: support::rubber_law(1e-4),
        preset: None,
    };
    let mass = m.pair.mass1;
    let t0 = 0.25 * mass; // v = 2√(T0/m) = 1 m/s
    let ctx = RuleContext {
        model: Some(&m),
        temperature: t0,
        mass,
        cache: &cache("rule_resolved_central"),
        progress: None,
    };
    let spec = RuleSpec::Constant {
        restitution: f64::NAN,
        tc: 0.0,
        from_central: true,
    };
    let ResolvedRule::Constant { restitution, .. } = resolve(&spec, &ctx).unwrap() else {
        panic!("constant expected");
    };
    let exact = solve(&m.pair, &m.law, None, 1.0, 0.0, &SolverOptions::default())
        .unwrap()
        .eps_n;
    assert!((restitution - exact).abs() < 1e-14);
    // Without a material: bad input.
    let ctx = RuleContext { model: None, ..ctx };
    let err = resolve(&spec, &ctx).unwrap_err();
    assert_eq!(err.exit_code(), 2);
}

#[test]
fn a_stale_cached_table_is_rebuilt_not_misread() {
    // A file at the cache path that this program cannot read (here: the
    // layout of file version 1) must be replaced by a fresh build, and the
    // key of a table must change with the file version (reference: the
    // documented key text of `edgas::rule::cache`).
    let model = dashpot();
    let cache = cache("stale-cache");
    let speeds = (1.0, 2.0);
    let options = TableCache::options(&model, speeds, 1e-6);
    let path = cache.path_for(&model, &options);
    std::fs::create_dir_all(&cache.dir).unwrap();
    std::fs::write(
        &path,
        "{\n  \"format\": \"edgas-rule-table\",\n  \"version\": 1,\n  \"data\": [\n    [0.0, 0.0, 1.0, 0.0, 1.0]\n  ]\n}\n",
    )
    .unwrap();
    let (table, at) = cache.table_for(&model, speeds, 1e-6, None).unwrap();
    assert_eq!(at, path);
    assert_eq!(table.provenance.requested_speeds, [1.0, 2.0]);
    let back = edgas::rule::file::load(&path).unwrap();
    assert_eq!(&back, table.as_ref());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(&format!("\"version\": {}", edgas::rule::file::VERSION)));
}

#[test]
fn a_table_build_reports_its_progress_from_start_to_finish() {
    // The callback hears Started (with the speeds and the cache folder),
    // as many Solved as were Planned (every planned solver run is done
    // once), and Finished last; a second call finds the table in the
    // cache and reports nothing.
    use edgas::rule::build::BuildProgress;
    use std::sync::Mutex;
    let model = dashpot();
    let cache = cache("progress");
    let events = Mutex::new(Vec::new());
    let record = |e: BuildProgress| events.lock().unwrap().push(e);
    cache
        .table_for(&model, (1.0, 2.0), 1e-6, Some(&record))
        .unwrap();
    let events = events.into_inner().unwrap();
    assert_eq!(
        events.first(),
        Some(&BuildProgress::Started {
            speeds: (1.0, 2.0),
            cache: cache.dir.clone()
        })
    );
    assert_eq!(events.last(), Some(&BuildProgress::Finished));
    let planned: u64 = events
        .iter()
        .map(|e| {
            if let BuildProgress::Planned(n) = e {
                *n
            } else {
                0
            }
        })
        .sum();
    let solved = events
        .iter()
        .filter(|e| **e == BuildProgress::Solved)
        .count() as u64;
    assert!(planned > 0);
    assert_eq!(solved, planned);
    let again = Mutex::new(0);
    let count = |_: BuildProgress| *again.lock().unwrap() += 1;
    cache
        .table_for(&model, (1.0, 2.0), 1e-6, Some(&count))
        .unwrap();
    assert_eq!(again.into_inner().unwrap(), 0);
}
