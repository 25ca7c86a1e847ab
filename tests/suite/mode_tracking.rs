//! Strain-energy shares against the eigenvalue sensitivity they must equal, and mode tracking
//! by MAC against modes whose identity is known.

use gearsweep::modal::{analyse, track, ModalAnalysis, ELEMENTS, MAC_THRESHOLD};
use gearsweep::model::{GearboxParams, ParamKey, Preset};

fn omega_sq(p: &GearboxParams) -> Vec<f64> {
    let m = analyse(&p.validate().unwrap()).unwrap();
    m.modes
        .iter()
        .map(|m| (m.natural_frequency_hz * std::f64::consts::TAU).powi(2))
        .collect()
}

#[test]
fn an_elements_strain_energy_share_is_the_log_sensitivity_of_the_eigenvalue() {
    // For K phi = w^2 M phi, d(w^2)/dk_e = phi^T K_e' phi / phi^T M phi, so the share of mode
    // j's strain energy in element e is k_e d ln(w_j^2) / dk_e: checked by central
    // differences on each shaft and mesh stiffness, for every mode of the seed.
    let base = Preset::Seed.params();
    let modes = analyse(&base.validate().unwrap()).unwrap();
    let keys = [
        ParamKey::ShaftStiffness(1),
        ParamKey::ShaftStiffness(2),
        ParamKey::ShaftStiffness(3),
        ParamKey::MeshStiffness(1),
        ParamKey::MeshStiffness(2),
    ];
    let w2 = omega_sq(&base);
    for (e, key) in keys.iter().enumerate() {
        let k = key.get(&base).unwrap();
        let h = 1e-5;
        let (mut up, mut down) = (base.clone(), base.clone());
        up.set(*key, k * (1.0 + h));
        down.set(*key, k * (1.0 - h));
        let (wu, wd) = (omega_sq(&up), omega_sq(&down));
        for j in 0..5 {
            let sensitivity = (wu[j] - wd[j]) / (2.0 * h) / w2[j];
            let share = modes.modes[j].strain_energy.shares()[e];
            assert!(
                (share - sensitivity).abs() < 1e-6,
                "mode {} in {}: share {share:.8} vs sensitivity {sensitivity:.8}",
                j + 1,
                ELEMENTS[e]
            );
        }
    }
    for m in &modes.modes {
        let total: f64 = m.strain_energy.shares().iter().sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
    // The 3458 Hz mode is the load inertia on shaft 3: almost none of it is in a mesh.
    assert!(modes.modes[4].strain_energy.mesh_total() < 1e-2);
}

/// The same analysis with its modes listed in another order.
fn reordered(m: &ModalAnalysis, order: [usize; 5]) -> ModalAnalysis {
    ModalAnalysis {
        modes: order.iter().map(|&i| m.modes[i].clone()).collect(),
        rigid_body_mode: m.rigid_body_mode,
    }
}

#[test]
fn tracking_follows_the_shape_not_the_rank() {
    let g = Preset::Seed.params().validate().unwrap();
    let base = analyse(&g).unwrap();
    // Itself: each mode is its own match, MAC 1.
    for (j, t) in track(&base, &base, g.inertia()).iter().enumerate() {
        assert_eq!(t.index, j);
        assert!((t.mac - 1.0).abs() < 1e-12);
    }
    // Modes 2 and 3 listed the other way round (as sorting does when two modes cross): the
    // tracking swaps them back.
    let swapped = reordered(&base, [0, 2, 1, 3, 4]);
    let t = track(&base, &swapped, g.inertia());
    assert_eq!(t.map(|t| t.index), [0, 2, 1, 3, 4]);
    // A shape halfway between two base modes matches neither clearly.
    let mut mixed = base.clone();
    let (a, b) = (base.modes[0].shape, base.modes[1].shape);
    mixed.modes[0].shape = std::array::from_fn(|i| a[i] + b[i]);
    let t = track(&base, &mixed, g.inertia());
    assert!(
        !t[0].is_clear() && t[0].mac < MAC_THRESHOLD,
        "MAC {}",
        t[0].mac
    );
}

#[test]
fn a_veering_pair_is_matched_by_shape_and_flagged_where_the_shapes_mix() {
    // Softening mesh 1 from the seed's km to half of it takes modes 3 and 4 (1803 and 1903 Hz)
    // through a veering: the shapes mix near 0.62 km and leave it exchanged between the two
    // frequency branches. Ranked by frequency, "mode 3" changes identity there; tracked by MAC
    // it does not, and where the shapes are mixed the match is flagged as ambiguous.
    use gearsweep::modal::mac;
    let base = Preset::Seed.params();
    let reference = analyse(&base.validate().unwrap()).unwrap();
    let (mut reordered, mut ambiguous) = (false, false);
    for step in 0..=20 {
        let mut p = base.clone();
        let k = 4.62e6 * 2f64.powf(-(step as f64) / 20.0);
        p.set(ParamKey::MeshStiffness(1), k);
        let g = p.validate().unwrap();
        let m = analyse(&g).unwrap();
        let t = track(&reference, &m, g.inertia());
        reordered |= t.iter().enumerate().any(|(j, t)| t.index != j);
        ambiguous |= t.iter().any(|t| !t.is_clear());
        // The assignment is one-to-one and at least as good as ranking by frequency.
        let mut used = t.map(|t| t.index);
        used.sort();
        assert_eq!(used, [0, 1, 2, 3, 4], "k = {k:.3e}");
        let by_rank: f64 = (0..5)
            .map(|j| mac(&reference.modes[j].shape, &m.modes[j].shape, g.inertia()))
            .sum();
        let tracked: f64 = t.iter().map(|t| t.mac).sum();
        assert!(
            tracked >= by_rank - 1e-12,
            "k = {k:.3e}: {tracked} < {by_rank}"
        );
        // Modes 1, 2 and 5 stay clear of the pair.
        for j in [0, 1, 4] {
            assert_eq!(t[j].index, j);
            assert!(
                t[j].is_clear(),
                "mode {} at k = {k:.3e}: MAC {}",
                j + 1,
                t[j].mac
            );
        }
    }
    assert!(
        reordered,
        "past the veering the pair is matched across ranks"
    );
    assert!(ambiguous, "inside the veering the mixed shapes are flagged");
}

fn margins(extra: &str) -> gearsweep::row::VariantRow {
    // The seed at 1296-1298 rpm puts 5 f_m1 on the 3458 Hz load-inertia mode, which holds
    // 0.1 % of its strain energy in the meshes.
    let text = format!(
        "[study]\nname = \"m\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [8200.0]\n\
         [simulation]\nt_end = 0.5\n[analysis]\nspeed_range_rpm = [1296.0, 1298.0]\n{extra}"
    );
    let study = gearsweep::study::parse_study(&text).unwrap();
    gearsweep::variant_run::run_variant(&study, 0).row
}

#[test]
fn the_critical_margin_ignores_modes_that_barely_strain_a_mesh() {
    let row = margins("");
    assert_eq!(row.resonance.mode, 5, "{:?}", row.resonance);
    assert_eq!(row.resonance.order, "5f_m1");
    assert!(row.resonance.margin < 1e-3);
    assert_ne!(row.critical.mode, 5, "{:?}", row.critical);
    assert!(row.critical.margin > 10.0 * row.resonance.margin.max(1e-4));
    // The tracked columns of the seed's own modes: MAC 1, energies as from the modal model.
    assert!((row.tracked[4].mac - 1.0).abs() < 1e-9);
    assert!(row.tracked[4].energy.mesh_total() < 1e-2);
    // critical_energy = 0 counts every mode: the plain margin again.
    let all = margins("critical_energy = 0.0\n");
    assert_eq!(all.critical, all.resonance);
}

#[test]
fn a_critical_energy_outside_zero_to_one_is_refused_naming_the_key() {
    let text = "[study]\nname = \"m\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [8200.0]\n\
                [analysis]\ncritical_energy = 1.5\n";
    let e = gearsweep::study::parse_study(text).unwrap_err().to_string();
    assert!(
        e.contains("analysis.critical_energy") && e.contains("[0, 1]"),
        "{e}"
    );
}

#[test]
fn sidebands_and_shaft_orders_enter_the_study_margin_by_hand() {
    // At 1296-1298 rpm, by hand from the seed's tooth counts: every critical mode against
    // mesh harmonics 1-5, shaft orders 1-2 and the +-f_r sidebands of every mesh harmonic.
    let row = margins("shaft_orders = 2\nsidebands = 1\ntooth_repeat = true\n");
    let g = gearsweep::model::Preset::Seed.params().validate().unwrap();
    let [m1, m2] = *g.meshes();
    let per_rpm_r1 = 1.0 / 60.0;
    let fr = [
        per_rpm_r1,
        per_rpm_r1 * f64::from(m1.teeth_pinion) / f64::from(m1.teeth_gear),
        per_rpm_r1 * f64::from(m1.teeth_pinion) / f64::from(m1.teeth_gear)
            * f64::from(m2.teeth_pinion)
            / f64::from(m2.teeth_gear),
    ];
    let fm = [
        f64::from(m1.teeth_pinion) * fr[0],
        f64::from(m2.teeth_pinion) * fr[1],
    ];
    let mut rays: Vec<f64> = Vec::new();
    for (i, f_mesh) in fm.iter().enumerate() {
        for h in 1..=5 {
            let carrier = f64::from(h) * f_mesh;
            rays.push(carrier);
            for s in [i, i + 1] {
                rays.extend([carrier - fr[s], carrier + fr[s]]);
            }
        }
    }
    for f in fr {
        rays.extend([f, 2.0 * f]);
    }
    let modal = gearsweep::modal::analyse(&g).unwrap();
    let mut expected = f64::INFINITY;
    for m in modal
        .modes
        .iter()
        .filter(|m| m.strain_energy.mesh_total() >= 0.1)
    {
        for per_rpm in &rays {
            let (lo, hi) = (per_rpm * 1296.0, per_rpm * 1298.0);
            let f = m.natural_frequency_hz;
            let d = if f < lo {
                (lo - f) / lo
            } else if f > hi {
                (f - hi) / hi
            } else {
                0.0
            };
            expected = expected.min(d);
        }
    }
    // (The tooth-repeat rays are far below every mode and never the closest.)
    assert!(
        (row.critical.margin - expected).abs() < 1e-12,
        "{:?} vs {expected}",
        row.critical
    );
    let mesh_only = margins("");
    assert!(row.critical.margin < mesh_only.critical.margin);
    assert!(
        row.critical.order.contains("f_r"),
        "a sideband or shaft order limits it: {:?}",
        row.critical
    );
}

#[test]
fn an_order_count_out_of_range_is_refused_naming_the_key_and_flag() {
    let text = "[study]\nname = \"m\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [8200.0]\n\
                [analysis]\nsidebands = 500\n";
    let e = gearsweep::study::parse_study(text).unwrap_err().to_string();
    assert!(e.contains("analysis.sidebands") && e.contains("100"), "{e}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args(["modes", "--shaft-orders", "101"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("Error: --shaft-orders"), "{err}");
}
