//! The contact-length mesh stiffness (exact and as its Fourier series), the involute geometry
//! it rests on, and the ISO 6336-1 mean stiffness, against independent answers.

use crate::common;

use gearsweep::model::{
    contact_length_coefficient, inverse_involute, involute, iso_stiffness, MeshPhase, MeshShape,
    MeshStiffnessSource, ParamKey, Preset, ShapeContact, StageGeometry,
};
use gearsweep::study::parse_study;

fn contact(eps_a: f64, eps_b: f64, terms: u32) -> ShapeContact {
    ShapeContact {
        profile_ratio: eps_a,
        overlap_ratio: eps_b,
        fourier_terms: terms,
    }
}

/// The n-th cosine coefficient of `f` over one period by the midpoint rule.
fn cosine_coefficient(f: impl Fn(f64) -> f64, n: u32, samples: usize) -> f64 {
    let sum: f64 = (0..samples)
        .map(|j| {
            let p = (j as f64 + 0.5) / samples as f64;
            f(p) * (std::f64::consts::TAU * f64::from(n) * p).cos()
        })
        .sum();
    2.0 * sum / samples as f64
}

#[test]
fn the_analytical_series_is_the_fourier_series_of_the_exact_contact_length() {
    // A helical pair (continuous, piecewise-linear length) and a spur pair (steps).
    for (eps_a, eps_b, samples, tol) in [(1.6, 0.7, 20_000, 1e-6), (1.75, 0.0, 200_000, 1e-4)] {
        let c = contact(eps_a, eps_b, 0);
        let exact = |p: f64| MeshShape::ContactLength.value(p, &c);
        let mean: f64 = (0..samples)
            .map(|j| exact((j as f64 + 0.5) / samples as f64))
            .sum::<f64>()
            / samples as f64;
        assert!(mean.abs() < tol, "eps {eps_a}/{eps_b}: mean {mean}");
        for n in 1..=8 {
            let numeric = cosine_coefficient(exact, n, samples);
            let analytic = contact_length_coefficient(n, eps_a, eps_b);
            assert!(
                (numeric - analytic).abs() < tol,
                "eps {eps_a}/{eps_b}, n {n}: {numeric} vs {analytic}"
            );
        }
    }
}

#[test]
fn a_spur_contact_length_is_the_rectangle_of_swing_km_over_eps() {
    // Single contact carries km / eps, double 2 km / eps: the rectangle with kv = km / (2 eps).
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::ContactLength;
    let g = p.validate().unwrap();
    let mut r = Preset::Seed.params();
    r.models.mesh_shape = MeshShape::Rectangular;
    for i in 0..2 {
        let eps = g.meshes()[i].contact.profile_ratio;
        r.meshes[i].kv_ratio = 1.0 / (2.0 * eps);
    }
    let rect = r.validate().unwrap();
    for i in 0..2 {
        let (a, b) = (&g.meshes()[i], &rect.meshes()[i]);
        for j in 0..997 {
            let t = j as f64 / 997.0 / a.frequency_hz * 3.0;
            let (ka, kb) = (a.stiffness(t), b.stiffness(t));
            assert!((ka - kb).abs() < 1e-9 * ka, "mesh {i} t {t}: {ka} vs {kb}");
        }
        // Single contact is km / eps.
        let single = a.stiffness(0.0);
        let eps = a.contact.profile_ratio;
        assert!((single - a.mean_stiffness / eps).abs() < 1e-9 * single);
    }
}

#[test]
fn a_whole_overlap_ratio_gives_a_constant_stiffness_and_the_series_converges() {
    // eps_beta = 1: a helical pair whose contact length never changes.
    let flat = contact(1.55, 1.0, 0);
    for j in 0..500 {
        let v = MeshShape::ContactLength.value(j as f64 / 500.0, &flat);
        assert!(v.abs() < 1e-12, "{v}");
    }
    // The truncated series approaches the exact shape in the mean square, as 1/N^3 for a
    // continuous shape; and its slope is the derivative of its value.
    let l2 = |terms: u32| {
        let c = contact(1.6, 0.4, terms);
        let e = contact(1.6, 0.4, 0);
        let n = 20_000;
        ((0..n)
            .map(|j| {
                let p = (j as f64 + 0.5) / n as f64;
                (MeshShape::ContactLength.value(p, &c) - MeshShape::ContactLength.value(p, &e))
                    .powi(2)
            })
            .sum::<f64>()
            / n as f64)
            .sqrt()
    };
    // The evaluated series is the sum of the analytical coefficients, up to 300 terms.
    for (eps_a, eps_b) in [(1.6, 0.4), (1.77, 0.0), (2.3, 1.35)] {
        let c = contact(eps_a, eps_b, 300);
        for p in [0.0, 0.137, 0.5, 0.861] {
            let sum: f64 = (1..=300)
                .map(|n| {
                    contact_length_coefficient(n, eps_a, eps_b)
                        * (std::f64::consts::TAU * f64::from(n) * p).cos()
                })
                .sum();
            let v = MeshShape::ContactLength.value(p, &c);
            assert!(
                (v - sum).abs() < 1e-10,
                "eps {eps_a}/{eps_b} p {p}: {v} vs {sum}"
            );
        }
    }
    let (e5, e20, e80) = (l2(5), l2(20), l2(80));
    assert!(e20 < e5 / 4.0 && e80 < e20 / 4.0, "{e5} {e20} {e80}");
    let c = contact(1.6, 0.4, 12);
    for p in [0.03, 0.21, 0.47, 0.8] {
        let h = 1e-6;
        let fd = (MeshShape::ContactLength.value(p + h, &c)
            - MeshShape::ContactLength.value(p - h, &c))
            / (2.0 * h);
        let slope = MeshShape::ContactLength.slope(p, &c);
        assert!(
            (fd - slope).abs() < 1e-6 * slope.abs().max(1.0),
            "{fd} vs {slope}"
        );
    }
}

#[test]
fn the_contact_length_jacobian_is_exact_under_rotation_phasing() {
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::ContactLength;
    p.models.mesh_phase = MeshPhase::Rotation;
    p.set(ParamKey::HelixAngleDeg(1), 12.0)
        .set(ParamKey::FaceWidth(1), 0.012)
        .set(ParamKey::FourierTerms, 9.0);
    let g = p.validate().unwrap();
    let x = common::disturbed_state(&g);
    common::assert_jacobian_matches_differences(&g, 1.3e-3, &x, "contact length, rotation");
}

#[test]
fn helical_and_shifted_geometry_match_hand_values() {
    let spur = StageGeometry {
        module: 2e-3,
        teeth: [20, 40],
        pressure_angle: 20f64.to_radians(),
        addendum: 1.0,
        profile_shift: [0.0; 2],
        helix_angle: 0.0,
        face_width: 0.02,
    };
    assert_eq!(spur.contact().overlap_ratio, 0.0);
    // Overlap ratio by its other form, b tan(beta) / (pi m_t): 0.85291 for 15 degrees.
    let helical = StageGeometry {
        helix_angle: 15f64.to_radians(),
        ..spur
    };
    let eps_b = helical.contact().overlap_ratio;
    assert!((eps_b - 0.85291).abs() < 1e-5, "{eps_b}");
    assert!(
        (eps_b - 0.02 * 15f64.to_radians().tan() / (std::f64::consts::PI * 2e-3)).abs() < 1e-12
    );
    // Profile shift: 20/20 teeth, x1 = x2 = 0.25 at 20 degrees: inv a_w = inv 20 + 2 tan 20
    // 0.5 / 40, a_w = 23.2992 degrees by bisection by hand.
    let shifted = StageGeometry {
        teeth: [20, 20],
        profile_shift: [0.25, 0.25],
        ..spur
    };
    let c = shifted.contact();
    assert!(
        (c.working_pressure_angle.to_degrees() - 23.2992).abs() < 1e-4,
        "{}",
        c.working_pressure_angle.to_degrees()
    );
    for y in [1e-6, 0.0149, 0.05, 0.3] {
        assert!((involute(inverse_involute(y)) - y).abs() < 1e-14 * y.max(1e-3));
    }
    // The contact ratio from first principles for the shifted pair.
    let (r, rb) = (0.02, 0.02 * 20f64.to_radians().cos());
    let ra = r + 2e-3 * 1.25;
    let a_w = 2.0 * rb / c.working_pressure_angle.cos();
    let eps = (2.0 * (ra * ra - rb * rb).sqrt() - a_w * c.working_pressure_angle.sin())
        / (std::f64::consts::PI * 2e-3 * 20f64.to_radians().cos());
    assert!(
        (c.profile_ratio - eps).abs() < 1e-12,
        "{} vs {eps}",
        c.profile_ratio
    );
    assert!((c.centre_distance - a_w).abs() < 1e-15);
}

#[test]
fn the_iso_stiffness_of_the_seed_stage_matches_the_hand_calculation() {
    // Stage 1: q' = 0.04723 + 0.15551/32 + 0.25791/80 = 0.0553136, c'_th = 18.079;
    // c' = c'_th 0.8 0.975 = 14.101 N/(mm um); eps_alpha 1.7467: c_gamma_alpha =
    // c' (0.75 eps + 0.25) = 21.999; at 10 mm face width and F_t = 25.62 N m / 25.44 mm =
    // 1007 N (100.7 N/mm, no load reduction): km = 21.999 * 10 * 1e6 * cos^2 20 = 1.9425e8.
    let mut p = Preset::Seed.params();
    p.models.mesh_stiffness = MeshStiffnessSource::Iso6336;
    p.set(ParamKey::FaceWidth(1), 0.010)
        .set(ParamKey::FaceWidth(2), 0.010);
    let g = p.validate().unwrap();
    let iso = g.meshes()[0].iso.unwrap();
    assert!((iso.c_th - 18.079).abs() < 2e-3, "{}", iso.c_th);
    assert!((iso.single - 14.101).abs() < 2e-3, "{}", iso.single);
    assert_eq!(iso.load_factor, 1.0);
    assert!((iso.km - 1.9425e8).abs() < 2e-4 * 1.9425e8, "{}", iso.km);
    // The model and its parameter column use it.
    assert_eq!(g.meshes()[0].mean_stiffness, iso.km);
    assert_eq!(g.params().meshes[0].stiffness, iso.km);
    // Twice the face width halves the specific load below 100 N/mm: c' falls by
    // (50.35 / 100)^0.25 = 0.8424, so km grows by 2 x 0.8424, not 2.
    let stage = p.stage_geometry(0);
    let wide = StageGeometry {
        face_width: 0.020,
        ..stage
    };
    let force = 1007.0;
    let narrow_km = iso_stiffness(&stage, force).unwrap().km;
    let wide_iso = iso_stiffness(&wide, force).unwrap();
    assert!((wide_iso.load_factor - (50.35f64 / 100.0).powf(0.25)).abs() < 1e-3);
    assert!((wide_iso.km / narrow_km - 2.0 * wide_iso.load_factor).abs() < 1e-12);
    // A positive profile shift on the pinion stiffens it (C4 x1 + C5 x1/z_n1 < 0).
    let shifted = StageGeometry {
        profile_shift: [0.4, 0.0],
        ..stage
    };
    assert!(iso_stiffness(&shifted, force).unwrap().c_th > iso.c_th);
}

#[test]
fn geometry_that_cannot_be_used_is_refused_with_the_key_to_change() {
    let mut p = Preset::Seed.params();
    p.models.mesh_stiffness = MeshStiffnessSource::Iso6336;
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("mesh1.face_width"), "{e}");
    p.set(ParamKey::FaceWidth(1), 0.01)
        .set(ParamKey::FaceWidth(2), 0.01)
        .set(
            ParamKey::ProfileShift(gearsweep::model::ToothedGear::Pinion1),
            1.5,
        )
        .set(
            ParamKey::ProfileShift(gearsweep::model::ToothedGear::Gear1),
            0.9,
        );
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("x1 + x2") && e.contains("2.4"), "{e}");
    let mut h = Preset::Seed.params();
    h.models.mesh_shape = MeshShape::ContactLength;
    h.set(ParamKey::HelixAngleDeg(2), 20.0);
    let e = h.validate().unwrap_err().to_string();
    assert!(e.contains("mesh2.face_width"), "{e}");
    // A fractional pitch-error seed is refused, not truncated.
    let mut s = Preset::Seed.params();
    s.set(ParamKey::ErrorSeed, 2.5);
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("error.seed") && e.contains("whole number"),
        "{e}"
    );
}

#[test]
fn a_key_the_model_does_not_use_is_refused_in_studies_and_on_the_command_line() {
    let study = |base: &str, axis: &str| {
        format!(
            "[study]\nname = \"t\"\n[base]\n{base}\n[[axis]]\n{axis}\n[simulation]\nt_end = 0.5\nnfft = 1024\n"
        )
    };
    let e = parse_study(&study(
        "mesh_shape = \"contact_length\"",
        "key = \"mesh1.kv_ratio\"\nvalues = [0.1, 0.2]",
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("mesh1.kv_ratio has no effect") && e.contains("contact ratios"),
        "{e}"
    );
    let e = parse_study(&study(
        "",
        "key = \"mesh2.face_width\"\nvalues = [0.01, 0.02]",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("mesh2.face_width has no effect"), "{e}");
    // The same axis is fine once the model uses it, and ISO's km varies with it.
    let s = parse_study(&study(
        "mesh_stiffness = \"iso6336\"\nset = { \"mesh1.face_width\" = 0.01 }",
        "key = \"mesh2.face_width\"\nvalues = [0.01, 0.02]",
    ))
    .unwrap();
    let km: Vec<f64> = (0..2)
        .map(|i| s.variant(i).params.validate().unwrap().meshes()[1].mean_stiffness)
        .collect();
    assert!(km[1] > 1.5 * km[0], "{km:?}");
    assert_ne!(s.variant(0).id, s.variant(1).id);
    let o = common::gearsweep(&[
        "simulate",
        "--t-end",
        "0.2",
        "--set",
        "mesh1.face_width=0.01",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("mesh1.face_width") && err.contains("no effect"),
        "{err}"
    );
}

#[test]
fn a_model_axis_compares_stiffness_models_in_one_study() {
    let study = |axes: &str| {
        format!(
            "[study]\nname = \"models\"\n[base]\nset = {{ \"mesh1.face_width\" = 0.01, \"mesh2.face_width\" = 0.01 }}\n{axes}\n[analysis]\nsteady_state = \"periodic\"\n"
        )
    };
    let text = study(
        "[[axis]]\nmodel = \"mesh_shape\"\nvalues = [\"sinusoid\", \"contact_length\"]\n[[axis]]\nmodel = \"mesh_stiffness\"\nvalues = [\"given\", \"iso6336\"]\n[[axis]]\nkey = \"mesh.kv_ratio\"\nvalues = [0.1, 0.2]",
    );
    let s = parse_study(&text).unwrap();
    assert_eq!(s.variant_count(), 8);
    let variants: Vec<_> = (0..8).map(|i| s.variant(i)).collect();
    let of = |shape: MeshShape, source: MeshStiffnessSource| {
        variants
            .iter()
            .filter(|v| {
                v.params.models.mesh_shape == shape && v.params.models.mesh_stiffness == source
            })
            .collect::<Vec<_>>()
    };
    for source in [MeshStiffnessSource::Given, MeshStiffnessSource::Iso6336] {
        // kv matters for the sinusoid, not for the contact length: the same gearbox twice.
        let sin = of(MeshShape::Sinusoid, source);
        let cl = of(MeshShape::ContactLength, source);
        assert_eq!((sin.len(), cl.len()), (2, 2));
        assert_ne!(sin[0].id, sin[1].id);
        assert_eq!(cl[0].id, cl[1].id);
        assert_ne!(sin[0].id, cl[0].id);
    }
    // Run it: the dataset names each row's models, and the ISO rows carry ISO's km.
    let dir = std::env::temp_dir().join(format!("gearsweep-models-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("models.toml");
    std::fs::write(&path, &text).unwrap();
    let out = dir.join("out");
    let o = common::gearsweep(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let df = common::dataset::read(&out.join("variants"));
    let col = |name: &str| -> Vec<String> {
        df.column(name)
            .unwrap()
            .str()
            .unwrap()
            .iter()
            .map(|v| v.unwrap().to_string())
            .collect()
    };
    let km: Vec<f64> = df
        .column("mesh1.stiffness")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    for ((shape, source), (v, k)) in col("mesh_shape")
        .iter()
        .zip(col("mesh_stiffness"))
        .zip(variants.iter().zip(&km))
    {
        assert_eq!(shape, v.params.models.mesh_shape.name());
        assert_eq!(source, v.params.models.mesh_stiffness.name());
        if source == "iso6336" {
            assert!((k - 1.9425e8).abs() < 1e-3 * 1.9425e8, "{k}");
        } else {
            assert_eq!(*k, 4.62e6);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    // Broken model axes, and keys no model of the study uses.
    for (axes, says) in [
        ("[[axis]]\nmodel = \"mesh_shap\"\nvalues = [\"sinusoid\"]", "did you mean 'mesh_shape'"),
        ("[[axis]]\nmodel = \"driver\"\nvalues = [\"torque\", \"diesel\"]", "valid: torque, induction_motor, prescribed_speed"),
        ("[[axis]]\nmodel = \"load\"\nvalues = [\"fan\", \"fan\"]", "listed twice"),
        ("[[axis]]\nmodel = \"load\"\nvalues = [2]", "names in quotes"),
        ("[[axis]]\nmodel = \"mesh_shape\"\nvalues = [\"contact_length\"]\n[[axis]]\nkey = \"mesh.kv_ratio\"\nvalues = [0.1, 0.2]", "mesh.kv_ratio has no effect"),
        ("[[axis]]\nmodel = \"driver\"\nvalues = [\"torque\"]\n[[axis]]\nmodel = \"driver\"\nvalues = [\"prescribed_speed\"]", "already varied"),
    ] {
        let e = parse_study(&study(axes)).unwrap_err().to_string();
        assert!(e.contains(says), "{axes}: {e}");
    }
    // With a model axis that uses it, a key axis is accepted.
    // (the base's face widths are used here only through the ISO choice)
    let ok = study("[[axis]]\nmodel = \"mesh_stiffness\"\nvalues = [\"given\", \"iso6336\"]\n[[axis]]\nmodel = \"driver\"\nvalues = [\"torque\", \"induction_motor\"]\n[[axis]]\nkey = \"driver.rated_slip\"\nvalues = [0.01, 0.03]");
    assert_eq!(parse_study(&ok).unwrap().variant_count(), 8);
}

#[test]
fn every_shapes_stiffness_extremes_are_its_scanned_ones() {
    // The extremes against a dense scan of the shape itself, and the spur contact length
    // against its closed form: floor(eps) or ceil(eps) pairs in contact, L / L_mean = n / eps.
    let scan = |shape: MeshShape, c: &ShapeContact| {
        (0..400_000).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), j| {
            let v = shape.value(j as f64 / 400_000.0, c);
            (lo.min(v), hi.max(v))
        })
    };
    let cases = [
        (MeshShape::Sinusoid, contact(1.6, 0.0, 0), 1e-9),
        (MeshShape::Rectangular, contact(1.6, 0.0, 0), 1e-12),
        (MeshShape::ContactLength, contact(1.6, 0.7, 0), 1e-5),
        (MeshShape::ContactLength, contact(1.75, 0.0, 0), 1e-12),
        (MeshShape::ContactLength, contact(1.6, 0.7, 12), 1e-6),
        (MeshShape::ContactLength, contact(1.75, 0.0, 25), 1e-5),
    ];
    for (shape, c, tol) in cases {
        let (lo, hi) = shape.extremes(&c);
        let (slo, shi) = scan(shape, &c);
        // The scan cannot beat the extremes; it comes within its spacing's reach of them.
        assert!(
            lo <= slo + 1e-12 && hi >= shi - 1e-12,
            "{shape:?} {c:?}: {lo} {hi} vs {slo} {shi}"
        );
        assert!(
            (lo - slo).abs() < tol && (hi - shi).abs() < tol,
            "{shape:?} {c:?}: {lo} {hi} vs {slo} {shi}"
        );
    }
    let (lo, hi) = MeshShape::ContactLength.extremes(&contact(1.75, 0.0, 0));
    assert!((lo - (1.0 / 1.75 - 1.0)).abs() < 1e-12 && (hi - (2.0 / 1.75 - 1.0)).abs() < 1e-12);
    // Through a gearbox: the mesh's range in N/m, km scaled for the contact length.
    let mut p = Preset::Seed.params();
    p.models.mesh_shape = MeshShape::ContactLength;
    p.set(ParamKey::MeshKvRatioBoth, 0.0);
    let g = p.validate().unwrap();
    let m = &g.meshes()[0];
    let (kmin, kmax) = m.stiffness_extremes();
    let (slo, shi) = scan(m.shape, &m.contact);
    assert_eq!(m.variation, m.mean_stiffness);
    assert!((kmin - m.mean_stiffness * (1.0 + slo)).abs() < 1e-9 * m.mean_stiffness);
    assert!((kmax - m.mean_stiffness * (1.0 + shi)).abs() < 1e-9 * m.mean_stiffness);
}
