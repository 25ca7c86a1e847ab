//! Modal analysis against independent answers: Holzer's transfer method for the natural
//! frequencies and shapes, and the quadratic eigenproblem for the damped modes.

use crate::common;

use nalgebra::{Complex, DMatrix};

use common::seed_with_kv;
use gearsweep::modal::analyse;
use gearsweep::model::{Gearbox, Preset, ShaftParams, N_DOF};

/// Holzer's method (torsional transfer through the chain, a mesh passing W = km delta): the
/// residual torque at the free load end for a unit driver amplitude, and the amplitudes.
fn holzer(g: &Gearbox, omega: f64) -> (f64, [f64; N_DOF]) {
    let w2 = omega * omega;
    let i = &g.inertia();
    let [s1, s2, s3] = &g.shafts();
    let [m1, m2] = &g.meshes();
    let th_d = 1.0;
    let t1 = w2 * i[0] * th_d;
    let th_p1 = th_d - t1 / s1.stiffness;
    let w_1 = (t1 + w2 * i[1] * th_p1) / m1.radius_pinion;
    let th_g1 = (m1.radius_pinion * th_p1 - w_1 / m1.mean_stiffness) / m1.radius_gear;
    let t2 = w_1 * m1.radius_gear + w2 * i[2] * th_g1;
    let th_p2 = th_g1 - t2 / s2.stiffness;
    let w_2 = (t2 + w2 * i[3] * th_p2) / m2.radius_pinion;
    let th_g2 = (m2.radius_pinion * th_p2 - w_2 / m2.mean_stiffness) / m2.radius_gear;
    let t3 = w_2 * m2.radius_gear + w2 * i[4] * th_g2;
    let th_l = th_g2 - t3 / s3.stiffness;
    (
        t3 + w2 * i[5] * th_l,
        [th_d, th_p1, th_g1, th_p2, th_g2, th_l],
    )
}

/// Roots of Holzer's residual, by a fine scan and bisection.
fn holzer_frequencies_hz(g: &Gearbox) -> Vec<f64> {
    let f = |w: f64| holzer(g, w).0;
    let mut roots = Vec::new();
    let (mut w, dw) = (10.0, 0.5);
    while w < 40_000.0 {
        let (a, b) = (w, w + dw);
        if f(a).signum() != f(b).signum() {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(lo).signum() == f(mid).signum() {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            roots.push(0.5 * (lo + hi) / std::f64::consts::TAU);
        }
        w = b;
    }
    roots
}

#[test]
fn natural_frequencies_match_holzer() {
    let g = seed_with_kv(0.2);
    let modal = analyse(&g).unwrap();
    let eig = modal.natural_frequencies_hz();
    let holzer = holzer_frequencies_hz(&g);
    eprintln!("eigen {eig:.4?}\nholzer {holzer:.4?}");
    assert_eq!(holzer.len(), 5, "Holzer found {holzer:?}");
    for (a, b) in eig.iter().zip(&holzer) {
        assert!((a - b).abs() < 1e-8 * b, "{a} vs {b}");
    }
    // Ascending, and the seed's lowest mode near 286 Hz (hand-checked with Holzer above).
    assert!(eig.windows(2).all(|w| w[0] < w[1]));
    assert!((eig[0] - 286.46).abs() < 0.01, "{}", eig[0]);
}

#[test]
fn mode_shapes_match_holzer_amplitudes() {
    let g = seed_with_kv(0.2);
    let modal = analyse(&g).unwrap();
    for m in &modal.modes {
        let (_, theta) = holzer(&g, m.natural_frequency_hz * std::f64::consts::TAU);
        let pivot = theta
            .iter()
            .copied()
            .fold(0.0f64, |p, v| if v.abs() > p.abs() { v } else { p });
        for (a, b) in m.shape.iter().zip(theta.iter().map(|v| v / pivot)) {
            assert!(
                (a - b).abs() < 1e-6,
                "mode at {} Hz: {a} vs {b}",
                m.natural_frequency_hz
            );
        }
    }
}

#[test]
fn rigid_body_mode_is_reported_apart_with_the_speed_ratios() {
    let g = seed_with_kv(0.2);
    let modal = analyse(&g).unwrap();
    assert_eq!(modal.modes.len(), 5);
    let u = modal.rigid_body_mode;
    // 32/80 and then 48/64: pinion 2 turns at 0.4, the load at 0.3 of the driver.
    let expected = [1.0, 1.0, 0.4, 0.4, 0.3, 0.3];
    for (a, b) in u.iter().zip(expected) {
        assert!((a - b).abs() < 1e-14, "{u:?}");
    }
    let k = g.mean_stiffness_matrix();
    let ku = k * nalgebra::SVector::<f64, 6>::from(u);
    assert!(ku.amax() < 1e-9 * k.amax(), "K u = {ku:?}");
}

#[test]
fn damped_eigenvalues_solve_the_quadratic_eigenproblem() {
    let g = seed_with_kv(0.2);
    let modal = analyse(&g).unwrap();
    let (m, c, k) = (
        g.mass_matrix(),
        g.damping_matrix(),
        g.mean_stiffness_matrix(),
    );
    for mode in &modal.modes {
        // lambda = -zeta |lambda| + i w_d with w_d = |lambda| sqrt(1 - zeta^2), from the
        // reported damped frequency and ratio alone.
        let wd = mode.damped_frequency_hz * std::f64::consts::TAU;
        let z = mode.damping_ratio;
        assert!(z > 0.0 && z < 1.0);
        let lambda = Complex::new(-z * wd / (1.0 - z * z).sqrt(), wd);
        // Non-proportional damping shifts |lambda| from the undamped frequency, but little.
        let wn = mode.natural_frequency_hz * std::f64::consts::TAU;
        assert!((lambda.norm() - wn).abs() < 0.05 * wn);
        let q = DMatrix::from_fn(6, 6, |i, j| {
            lambda * lambda * m[(i, j)] + lambda * c[(i, j)] + Complex::new(k[(i, j)], 0.0)
        });
        let sv = q.singular_values();
        let (smin, smax) = (sv.min(), sv.max());
        assert!(
            smin < 1e-9 * smax,
            "mode {} Hz: sigma_min/sigma_max = {:e}",
            mode.natural_frequency_hz,
            smin / smax
        );
    }
}

#[test]
fn undamped_gearbox_has_zero_damping_ratios() {
    let mut p = Preset::Seed.params();
    p.shafts = p.shafts.map(|s| ShaftParams { damping: 0.0, ..s });
    let g = p.validate().unwrap();
    let modal = analyse(&g).unwrap();
    for m in &modal.modes {
        assert!(m.damping_ratio.abs() < 1e-7, "{m:?}");
        assert!(
            (m.damped_frequency_hz - m.natural_frequency_hz).abs() < 1e-6 * m.natural_frequency_hz
        );
    }
}

#[test]
fn mesh_stiffness_variation_does_not_change_the_mean_system_modes() {
    let a = analyse(&seed_with_kv(0.0)).unwrap();
    let b = analyse(&seed_with_kv(0.4)).unwrap();
    assert_eq!(a.natural_frequencies_hz(), b.natural_frequencies_hz());
}

#[test]
fn mesh_damping_ratio_is_the_damping_of_the_isolated_mesh_mode() {
    use gearsweep::model::ParamKey;
    // Shafts 1e-6 as stiff as the seed's and undamped: the gears of each mesh vibrate on
    // their mesh alone, at sqrt(km / m_e), with exactly the mesh's damping ratio.
    let mut p = gearsweep::model::Preset::Seed.params();
    for s in 1..=3 {
        let k = ParamKey::ShaftStiffness(s).get(&p).unwrap();
        p.set(ParamKey::ShaftStiffness(s), k * 1e-6)
            .set(ParamKey::ShaftDamping(s), 0.0);
    }
    p.set(ParamKey::MeshKvRatioBoth, 0.0)
        .set(ParamKey::MeshDampingRatio(1), 0.05)
        .set(ParamKey::MeshDampingRatio(2), 0.02);
    let g = p.validate().unwrap();
    let modal = gearsweep::modal::analyse(&g).unwrap();
    for (i, zeta) in [(0, 0.05), (1, 0.02)] {
        let m = &g.meshes()[i];
        let (ip, ig) = (g.inertia()[m.pinion.index()], g.inertia()[m.gear.index()]);
        let m_e = 1.0 / (m.radius_pinion.powi(2) / ip + m.radius_gear.powi(2) / ig);
        let f = (m.mean_stiffness / m_e).sqrt() / std::f64::consts::TAU;
        let mode = modal
            .modes
            .iter()
            .min_by(|a, b| {
                (a.natural_frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.natural_frequency_hz - f).abs())
            })
            .unwrap();
        assert!(
            (mode.natural_frequency_hz - f).abs() < 1e-3 * f,
            "{} vs {f}",
            mode.natural_frequency_hz
        );
        assert!(
            (mode.damping_ratio - zeta).abs() < 1e-3 * zeta,
            "mesh {i}: {} vs {zeta}",
            mode.damping_ratio
        );
    }
}
