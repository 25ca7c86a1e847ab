//! Safe stiffness intervals against closed-form bounds and against the margin they promise.

use gearsweep::campbell::{critical_margin, mesh_hz_per_rpm, SpeedRange};
use gearsweep::intervals::{intervals, IntervalError, IntervalRequest};
use gearsweep::modal::analyse;
use gearsweep::model::{Dof, GearboxParams, ParamKey, Preset};

fn request(key: ParamKey, range: [f64; 2], speed: [f64; 2], harmonics: u32) -> IntervalRequest {
    IntervalRequest {
        key,
        range,
        speed_range: SpeedRange::new(speed[0], speed[1]).unwrap(),
        margin: 0.05,
        harmonics,
        critical_energy: 0.1,
        tolerance: 1e-9,
    }
}

fn margin_at(base: &GearboxParams, r: &IntervalRequest, value: f64) -> f64 {
    let mut p = base.clone();
    p.set(r.key, value);
    let g = p.validate().unwrap();
    let m = analyse(&g).unwrap();
    critical_margin(
        &m,
        mesh_hz_per_rpm(&g),
        r.speed_range,
        r.harmonics,
        r.critical_energy,
    )
    .margin
}

#[test]
fn a_two_inertia_reduction_has_its_hand_computed_bounds() {
    // Every shaft and mesh 2 made 1e4 times stiffer than mesh 1's range: the chain is two
    // rigid bodies on mesh 1, J_a = I_D + I_P1 and J_b = I_G1 + I_P2 + (I_G2 + I_L) (R_P2 /
    // R_G2)^2 at gear 1, with w^2 = k (R_P1^2 / J_a + R_G1^2 / J_b). A band (lo, hi) of
    // frequencies is forbidden for k in ((2 pi lo)^2 / s, (2 pi hi)^2 / s), s that bracket.
    let mut p = Preset::Seed.params();
    for i in 1..=3 {
        p.set(ParamKey::ShaftStiffness(i), 1e8);
    }
    p.set(ParamKey::MeshStiffness(2), 1e11);
    let g = p.validate().unwrap();
    let i = g.inertia();
    let [m1, m2] = g.meshes();
    let ratio = m2.radius_pinion / m2.radius_gear;
    let j_a = i[Dof::Driver.index()] + i[Dof::Pinion1.index()];
    let j_b = i[Dof::Gear1.index()]
        + i[Dof::Pinion2.index()]
        + (i[Dof::Gear2.index()] + i[Dof::Load.index()]) * ratio * ratio;
    let s = m1.radius_pinion.powi(2) / j_a + m1.radius_gear.powi(2) / j_b;
    let r = request(ParamKey::MeshStiffness(1), [1e5, 1e8], [780.0, 860.0], 3);
    let found = intervals(&p, &r).unwrap();
    let slopes = mesh_hz_per_rpm(&g);
    let k_of = |f: f64| (std::f64::consts::TAU * f).powi(2) / s;
    let mut expected: Vec<(f64, f64, String)> = Vec::new();
    for (m, slope) in slopes.iter().enumerate() {
        for h in 1..=3 {
            let lo = 0.95 * f64::from(h) * slope * 780.0;
            let hi = 1.05 * f64::from(h) * slope * 860.0;
            let name = gearsweep::model::harmonic_name(h, &format!("f_m{}", m + 1));
            expected.push((k_of(lo), k_of(hi), name));
        }
    }
    // The soft mode is mode 1; its forbidden pieces are the bands' images under k(f).
    let pieces: Vec<_> = found.forbidden.iter().filter(|f| f.mode == 1).collect();
    assert_eq!(pieces.len(), expected.len(), "{pieces:?}");
    for (lo, hi, name) in &expected {
        let piece = pieces
            .iter()
            .find(|f| &f.order == name)
            .unwrap_or_else(|| panic!("no piece for {name}"));
        // The stiff elements are finite (1e4 x): the reduction is good to about 1e-4.
        assert!(
            (piece.from / lo - 1.0).abs() < 1e-3,
            "{name}: {} vs {lo}",
            piece.from
        );
        assert!(
            (piece.to / hi - 1.0).abs() < 1e-3,
            "{name}: {} vs {hi}",
            piece.to
        );
    }
    // The stiff modes are far above every band: nothing else is forbidden.
    assert!(found.forbidden.iter().all(|f| f.mode == 1));
}

#[test]
fn every_interval_end_has_the_requested_margin_and_the_insides_keep_it() {
    let base = Preset::Seed.params();
    for key in [
        ParamKey::MeshStiffnessBoth,
        ParamKey::MeshStiffness(2),
        ParamKey::Inertia(Dof::Gear1),
    ] {
        let v = key
            .targets()
            .first()
            .copied()
            .unwrap_or(key)
            .get(&base)
            .unwrap();
        let r = request(key, [v / 4.0, v * 4.0], [780.0, 860.0], 3);
        let found = intervals(&base, &r).unwrap();
        assert!(
            !found.safe.is_empty(),
            "{}: no safe interval to check",
            key.name()
        );
        for [lo, hi] in &found.safe {
            for end in [*lo, *hi] {
                if end == r.range[0] || end == r.range[1] {
                    continue;
                }
                let m = margin_at(&base, &r, end);
                assert!(
                    (m - r.margin).abs() < 1e-6,
                    "{} = {end}: margin {m}",
                    key.name()
                );
            }
            let inside = margin_at(&base, &r, (lo * hi).sqrt());
            assert!(
                inside >= r.margin,
                "{} inside [{lo}, {hi}]: {inside}",
                key.name()
            );
        }
        // Between safe intervals the margin is short.
        for w in found.safe.windows(2) {
            let gap = (w[0][1] * w[1][0]).sqrt();
            assert!(
                margin_at(&base, &r, gap) < r.margin,
                "{} at {gap}",
                key.name()
            );
        }
    }
}

#[test]
fn a_key_the_frequencies_are_not_monotone_in_is_refused() {
    let base = Preset::Seed.params();
    let r = request(ParamKey::MeshKvRatio(1), [0.05, 0.3], [780.0, 860.0], 3);
    assert!(matches!(
        intervals(&base, &r),
        Err(IntervalError::NotMonotone { .. })
    ));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args(["intervals", "--vary", "speed_rpm"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("Error: speed_rpm") && err.contains("not monotone"),
        "{err}"
    );
}
