//! The vector (AVX2 + FMA) lookup against the portable scalar lookup: the
//! same interpolant summed in another order, so they agree to rounding. On
//! a CPU without AVX2/FMA both calls take the portable path and the test
//! compares it with itself.

mod support;

use edgas::contact::{NormalLaw, Pair};
use edgas::rule::check::random_points;
use edgas::rule::{BuildOptions, Lookup, RuleTable, build};

fn coarse(pair: &Pair, law: &NormalLaw, vmin: f64, vmax: f64, order: usize) -> RuleTable {
    let mut options = BuildOptions::new(vmin, vmax);
    options.order = order;
    options.resolution = Some((8, 8));
    options.random_checks = 10;
    build(pair, law, &options, None).unwrap()
}

#[test]
fn vector_lookup_equals_the_portable_lookup_to_rounding() {
    // Reference: `lookup_portable`, the scalar tensor-product Lagrange sum.
    // Tolerance from rounding: each result is a sum of P² = 36 products
    // w_i w_j f_ij with |f| ≲ 5 (p, q, ε*, τ*/τ_unit) and Σ|w_i w_j| ≤ Λ²,
    // Λ ≈ 3.1 the Lebesgue constant of 6-point equispaced Lagrange
    // interpolation; a different summation order changes the sum by at most
    // ~2·36·Λ²·5·1.1e-16 ≈ 4e-13 (worst case; typical ~1e-15), and the
    // rebuild (|n*| = 1, |g*| ≤ 1) does not amplify it. Hence 1e-12.
    let models = [
        (support::fig4_pair(), support::fig4_law(1000.0), 0.01, 10.0),
        (
            support::rubber_pair(),
            support::rubber_law(1e-4),
            0.05,
            50.0,
        ),
    ];
    for (pair, law, vmin, vmax) in models {
        for order in [4, 6] {
            let table = coarse(&pair, &law, vmin, vmax, order);
            let unit = table.grid.time_unit;
            let mut points = random_points(&table, 20_000, 5);
            // Nodes, binade ends and the range ends too.
            let (x, y) = (table.grid.eccentricity, table.grid.speed);
            points.push((0.0, y.top()));
            points.push((0.0, y.base));
            points.push((0.999_999, y.base * 2.0));
            points.push((0.5, y.base * (1.0 + 3.0 / y.per_binade as f64)));
            points.push((edgas::rule::eccentricity_of(x.base * 3.0), y.top()));
            let mut compared = 0;
            for (e, v) in points {
                match (table.lookup(e, v), table.lookup_portable(e, v)) {
                    (Lookup::Table(a), Lookup::Table(b)) => {
                        for k in 0..2 {
                            assert!(
                                (a.velocity[k] - b.velocity[k]).abs() < 1e-12,
                                "order {order}, e={e}, v={v}: {a:?} vs {b:?}"
                            );
                            assert!(
                                (a.release_normal[k] - b.release_normal[k]).abs() < 1e-12,
                                "order {order}, e={e}, v={v}: {a:?} vs {b:?}"
                            );
                        }
                        assert!(
                            (a.release_time - b.release_time).abs() / unit < 1e-12,
                            "order {order}, e={e}, v={v}: {a:?} vs {b:?}"
                        );
                        compared += 1;
                    }
                    (a, b) => assert_eq!(a, b, "e={e}, v={v}"),
                }
            }
            assert!(compared >= 20_000, "{compared}");
        }
    }
}
