//! The rectangular mesh stiffness against the contact ratio it comes from.

use gearsweep::model::{contact_ratio, MeshShape, ParamKey, Preset};

/// The module-free textbook form, written independently of the library's.
fn textbook(z: [f64; 2], alpha_deg: f64, h: f64) -> f64 {
    let a = alpha_deg.to_radians();
    let path = |z: f64| ((z + 2.0 * h).powi(2) - (z * a.cos()).powi(2)).sqrt();
    (path(z[0]) + path(z[1]) - (z[0] + z[1]) * a.sin()) / (2.0 * std::f64::consts::PI * a.cos())
}

#[test]
fn the_contact_ratio_is_the_textbook_one() {
    // 20 teeth on 20 teeth, 20 degrees, full depth: 1.557 by hand.
    let eps = contact_ratio(2e-3, [20, 20], 20f64.to_radians(), 1.0);
    assert!((eps - 1.557).abs() < 1e-3, "{eps}");
    for (z, alpha, h) in [
        ([32, 80], 20.0, 1.0),
        ([48, 120], 25.0, 0.8),
        ([17, 60], 14.5, 1.0),
    ] {
        let lib = contact_ratio(1.59e-3, z, f64::to_radians(alpha), h);
        let book = textbook([f64::from(z[0]), f64::from(z[1])], alpha, h);
        assert!((lib - book).abs() < 1e-12, "{z:?}: {lib} vs {book}");
    }
}

#[test]
fn the_rectangular_stiffness_has_the_contact_ratios_mean_and_duty() {
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::Rectangular;
    p.set(ParamKey::MeshKvRatioBoth, 0.3);
    let g = p.validate().unwrap();
    for (i, m) in g.meshes().iter().enumerate() {
        let teeth = [m.teeth_pinion, m.teeth_gear];
        let eps = textbook([f64::from(teeth[0]), f64::from(teeth[1])], 20.0, 1.0);
        let n = 200_000;
        let period = 1.0 / m.frequency_hz;
        let k: Vec<f64> = (0..n)
            .map(|j| m.stiffness((j as f64 + 0.5) / n as f64 * period))
            .collect();
        let mean = k.iter().sum::<f64>() / n as f64;
        assert!(
            (mean - m.mean_stiffness).abs() < 1e-4 * m.mean_stiffness,
            "mesh {i}: mean {mean}"
        );
        let double = k.iter().filter(|v| **v > m.mean_stiffness).count() as f64 / n as f64;
        assert!(
            (double - (eps - 1.0)).abs() < 1e-4,
            "mesh {i}: duty {double} vs {}",
            eps - 1.0
        );
        let (lo, hi) = k
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!((hi - lo - 2.0 * m.variation).abs() < 1e-9 * m.mean_stiffness);
        // Single contact (low) is centred on phase 0, where the sinusoid has its minimum too.
        assert_eq!(m.stiffness(0.0), lo);
    }
    // The shape stays periodic with the meshes' period: Floquet analysis applies.
    assert!(g.is_periodic());
    assert!(gearsweep::floquet::analyse(&g).is_ok());
}

#[test]
fn a_rectangle_that_would_go_negative_is_refused() {
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::Rectangular;
    p.set(ParamKey::MeshKvRatioBoth, 0.9);
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("goes negative in single contact"), "{e}");
    p.set(ParamKey::MeshKvRatioBoth, 0.2)
        .set(ParamKey::AddendumCoefficient, 0.3);
    let e = p.validate().unwrap_err().to_string();
    assert!(
        e.contains("contact ratio") && e.contains("outside [1, 2)"),
        "{e}"
    );
}
