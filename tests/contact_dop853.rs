//! The DOP853 tableau (src/contact/dop853.rs): the order conditions of
//! Butcher's rooted trees, and the convergence orders of the step, the
//! embedded estimates and the dense output on a nonlinear problem with a
//! closed-form solution.

use edgas::contact::dop853::{self, tableau};
use edgas::contact::rk::System;

/// A rooted tree: its order, its density γ, and its elementary weight
/// Φ_i = Π over children c of (A Φ(c))_i on the first `STAGES` stages.
struct Tree {
    order: usize,
    gamma: f64,
    phi: Vec<f64>,
}

const STAGES: usize = 12;

/// All rooted trees through `max_order`, each generated once as the
/// multiset of its subtrees (non-increasing subtree ids). Counts per order
/// must be 1, 1, 2, 4, 9, 20, 48, 115 (OEIS A000081).
fn trees(max_order: usize) -> Vec<Tree> {
    let a = &tableau::A;
    let mut all = vec![Tree {
        order: 1,
        gamma: 1.0,
        phi: vec![1.0; STAGES],
    }];
    for n in 2..=max_order {
        // Subtree multisets with total order n − 1, ids non-increasing.
        let mut new = Vec::new();
        let mut stack: Vec<(Vec<usize>, usize, usize)> = vec![(Vec::new(), n - 1, all.len())];
        while let Some((children, left, max_id)) = stack.pop() {
            if left == 0 {
                new.push(children);
                continue;
            }
            for (id, tree) in all.iter().enumerate().take(max_id) {
                if tree.order <= left {
                    let mut c = children.clone();
                    c.push(id);
                    stack.push((c, left - tree.order, id + 1));
                }
            }
        }
        for children in new {
            let mut phi = vec![1.0; STAGES];
            let mut gamma = n as f64;
            for &c in &children {
                for (i, p) in phi.iter_mut().enumerate() {
                    let s: f64 = a[i][..i].iter().zip(&all[c].phi).map(|(a, p)| a * p).sum();
                    *p *= s;
                }
                gamma *= all[c].gamma;
            }
            all.push(Tree {
                order: n,
                gamma,
                phi,
            });
        }
    }
    all
}

/// Largest |Σ b_i Φ_i(t) − 1/γ(t)| over the trees of order ≤ `order`.
fn worst_residual(b: &[f64; STAGES], trees: &[Tree], order: usize) -> f64 {
    trees
        .iter()
        .filter(|t| t.order <= order)
        .map(|t| {
            let s: f64 = b.iter().zip(&t.phi).map(|(b, p)| b * p).sum();
            (s - 1.0 / t.gamma).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn dop853_satisfies_the_order_conditions() {
    // Reference: Butcher's order conditions Σ b_i Φ_i(t) = 1/γ(t) for every
    // rooted tree t with |t| ≤ p (HNW I, §II.2, Theorem 2.13). Tolerance:
    // the coefficients are typed to ~30 digits and rounded to f64; the
    // elementary weights involve sums of ≤ 12 products of entries up to
    // |a| ≈ 44, so the rounding residual is ≲ 12·44²·1e-16 ≈ 2e-12; a typo
    // in any digit up to the 12th would exceed it.
    let all = trees(8);
    let counts: Vec<usize> = (1..=8)
        .map(|n| all.iter().filter(|t| t.order == n).count())
        .collect();
    assert_eq!(counts, [1, 1, 2, 4, 9, 20, 48, 115]);
    // Row sums equal the nodes (c_i = Σ_j a_ij), all 16 stages.
    for i in 0..16 {
        let s: f64 = tableau::A[i].iter().sum();
        assert!((s - tableau::C[i]).abs() < 1e-14, "row {i}: {s}");
    }
    let r8 = worst_residual(&tableau::B, &all, 8);
    assert!(r8 < 2e-12, "order 8: {r8}");
    let r5 = worst_residual(&tableau::B5, &all, 5);
    assert!(r5 < 2e-12, "embedded order 5: {r5}");
    let r3 = worst_residual(&tableau::B3, &all, 3);
    assert!(r3 < 2e-12, "embedded order 3: {r3}");
    // And they are not of higher order (the estimates do estimate).
    assert!(worst_residual(&tableau::B5, &all, 6) > 1e-6);
    assert!(worst_residual(&tableau::B3, &all, 4) > 1e-6);
}

/// u' = 1, v' = v cos u: v(t) = v0 exp(sin(u0 + t) − sin u0). Nonlinear in
/// (u, v), so the elementary differentials of distinct trees differ.
struct Exponential;

impl System<2> for Exponential {
    fn rhs(&self, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = 1.0;
        dy[1] = y[1] * y[0].cos();
    }
}

fn exact(t: f64) -> f64 {
    let u0 = 0.3_f64;
    ((u0 + t).sin() - u0.sin()).exp()
}

fn errors(h: f64) -> [f64; 4] {
    let y0 = [0.3, 1.0];
    let mut k1 = [0.0; 2];
    Exponential.rhs(&y0, &mut k1);
    let step = dop853::step(&Exponential, &y0, &k1, h);
    let dense = step.dense_output(&Exponential);
    assert_eq!(dense.at(0.0), y0);
    assert!((dense.at(1.0)[1] - step.y1[1]).abs() < 1e-15);
    let mut dense_err: f64 = 0.0;
    for theta in [0.2, 0.5, 0.8] {
        dense_err = dense_err.max((dense.at(theta)[1] - exact(theta * h)).abs());
    }
    [
        (step.y1[1] - exact(h)).abs(),
        dense_err,
        step.err5[1].abs(),
        step.err3[1].abs(),
    ]
}

#[test]
fn dop853_orders_on_a_nonlinear_problem() {
    // Reference: the closed-form solution. Local errors scale as h^(p+1):
    // step p = 8, dense output 7, embedded 5th- and 3rd-order solutions
    // (their differences from y1) 5 and 3; the ratios E(h)/E(h/2) → 2^(p+1),
    // asserted half a unit below the ideal exponent (h is not infinitesimal).
    let e1 = errors(0.4);
    let e2 = errors(0.2);
    let slope = |i: usize| (e1[i] / e2[i]).log2();
    assert!(slope(0) > 8.5, "step: {}", slope(0));
    assert!(slope(1) > 7.5, "dense: {}", slope(1));
    assert!(slope(2) > 5.5, "err5: {}", slope(2));
    assert!(slope(3) > 3.5, "err3: {}", slope(3));
    // The 5th-order estimate exceeds the true 8th-order error.
    assert!(e2[2] > e2[0]);
}
