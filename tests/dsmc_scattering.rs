//! The collision geometry DSMC samples, seen from outside: for elastic
//! smooth hard spheres with impact points uniform in the disc (dp/de = 2e,
//! uniform azimuth), the scattering of the relative velocity is isotropic.

use edgas::dsmc::kernel::constant_outgoing;
use edgas::dsmc::{Dsmc, DsmcGeometry};
use glam::DVec3;

#[test]
fn elastic_scattering_is_isotropic_in_polar_angle_and_azimuth() {
    // Two particles: every candidate is the same pair, so collision k turns
    // the relative velocity g_k into g_{k+1} and the sequence shows each
    // collision's geometry. Reference (closed form): elastic smooth hard
    // spheres scatter isotropically, so the angle θ between ĝ_k and ĝ_{k+1}
    // has cos θ = 2e² − 1 uniform on [−1, 1] (e² uniform), i.e. ⟨cos θ⟩ = 0,
    // ⟨cos² θ⟩ = 1/3, and the azimuth φ of ĝ_{k+1} around ĝ_k is uniform
    // and independent of θ: ⟨cos φ⟩ = ⟨sin φ⟩ = ⟨cos 2φ⟩ = ⟨sin 2φ⟩ = 0 and
    // ⟨cos θ cos φ⟩ = 0. φ is measured in a frame built here from the lab
    // x axis (Gram–Schmidt), not from the sampler's basis.
    // Noise: K = 4·10⁵ independent collisions (the angles of one collision
    // do not depend on earlier ones, by isotropy). Var cos θ = 1/3,
    // Var cos² θ = 1/5 − 1/9 = 4/45, Var cos φ = Var sin φ = Var cos 2φ =
    // Var sin 2φ = 1/2, Var(cos θ cos φ) = 1/6; σ = √(Var/K): 9.1·10⁻⁴,
    // 4.7·10⁻⁴, 1.1·10⁻³, 6.5·10⁻⁴. Tolerance 5σ each.
    let k = 400_000u64;
    let geometry = DsmcGeometry {
        sigma: 1.0,
        mass: 1.0,
        volume: 1.0,
        g2: 1.0,
    };
    let mut dsmc = Dsmc::new(
        &[DVec3::new(0.3, -0.2, 0.5), DVec3::new(-0.3, 0.2, -0.5)],
        geometry,
        21,
    );
    let mut rule = |e: f64, _v: f64| constant_outgoing(1.0, e);
    let relative = |d: &Dsmc| {
        let v = d.velocities();
        (v[1] - v[0]).normalize()
    };
    let mut before = relative(&dsmc);
    let (mut cos_t, mut cos_t2, mut cos_t_cos_p) = (0.0, 0.0, 0.0);
    let (mut cos_p, mut sin_p, mut cos_2p, mut sin_2p) = (0.0, 0.0, 0.0, 0.0);
    for c in 1..=k {
        dsmc.advance(&mut rule, c, f64::INFINITY);
        let after = relative(&dsmc);
        let p1 = (DVec3::X - DVec3::X.dot(before) * before).normalize();
        let p2 = before.cross(p1);
        let ct = after.dot(before);
        let phi = after.dot(p2).atan2(after.dot(p1));
        cos_t += ct;
        cos_t2 += ct * ct;
        cos_t_cos_p += ct * phi.cos();
        cos_p += phi.cos();
        sin_p += phi.sin();
        cos_2p += (2.0 * phi).cos();
        sin_2p += (2.0 * phi).sin();
        before = after;
    }
    assert_eq!(dsmc.counters.collisions, k);
    let kf = k as f64;
    for (name, sum, want, sigma) in [
        ("<cos θ>", cos_t, 0.0, 9.1e-4),
        ("<cos² θ>", cos_t2, 1.0 / 3.0, 4.7e-4),
        ("<cos φ>", cos_p, 0.0, 1.1e-3),
        ("<sin φ>", sin_p, 0.0, 1.1e-3),
        ("<cos 2φ>", cos_2p, 0.0, 1.1e-3),
        ("<sin 2φ>", sin_2p, 0.0, 1.1e-3),
        ("<cos θ cos φ>", cos_t_cos_p, 0.0, 6.5e-4),
    ] {
        let mean = sum / kf;
        assert!(
            (mean - want).abs() < 5.0 * sigma,
            "{name} = {mean}, closed form {want} (5σ = {})",
            5.0 * sigma
        );
    }
}

#[test]
fn same_seed_gives_identical_states_however_the_run_is_split() {
    // Reference: determinism (same input + seed = identical output, bit for
    // bit), and a run advanced in stretches (by collision targets and by
    // time limits) equals one advanced at once: the sampler's state is
    // carried whole between calls.
    let velocities: Vec<DVec3> = (0..1000)
        .map(|k| {
            let x = k as f64;
            DVec3::new((0.37 * x).sin(), (0.71 * x).cos(), (1.3 * x).sin() * 0.5)
        })
        .collect();
    let geometry = DsmcGeometry {
        sigma: 1.0,
        mass: 1.0,
        volume: 1e4,
        g2: 1.0,
    };
    let mut rule = |e: f64, _v: f64| constant_outgoing(0.8, e);
    let mut whole = Dsmc::new(&velocities, geometry, 5);
    whole.advance(&mut rule, 30_000, f64::INFINITY);
    let mut split = Dsmc::new(&velocities, geometry, 5);
    for target in [1, 999, 1000, 1001, 7_777, 20_000] {
        split.advance(&mut rule, target, f64::INFINITY);
    }
    // Stretches ended by a time limit before the collision target.
    let stop = split.time;
    for k in 1..=5 {
        split.advance(&mut rule, 30_000, stop * (1.0 + 0.01 * k as f64));
    }
    split.advance(&mut rule, 30_000, f64::INFINITY);
    assert_eq!(whole.counters.collisions, 30_000);
    assert_eq!(split.counters.collisions, 30_000);
    assert_eq!(whole.counters.candidates, split.counters.candidates);
    assert_eq!(
        whole.counters.eccentricity_histogram,
        split.counters.eccentricity_histogram
    );
    assert_eq!(
        whole.counters.energy_dissipated.to_bits(),
        split.counters.energy_dissipated.to_bits()
    );
    let (a, b) = (whole.velocities(), split.velocities());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_array() == y.to_array()));
}
