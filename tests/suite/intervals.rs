//! Safe stiffness intervals against closed-form bounds and against the margin they promise.

use gearsweep::campbell::{critical_margin, excitations, ExcitationOrders, SpeedRange};
use gearsweep::intervals::{intervals, margin_map, IntervalError, IntervalRequest, MapRequest};
use gearsweep::modal::analyse;
use gearsweep::model::{Dof, GearboxParams, ParamKey, Preset};

fn request(key: ParamKey, range: [f64; 2], speed: [f64; 2], harmonics: u32) -> IntervalRequest {
    IntervalRequest {
        key,
        range,
        speed_range: SpeedRange::new(speed[0], speed[1]).unwrap(),
        margin: 0.05,
        orders: ExcitationOrders::mesh(harmonics),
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
        &excitations(&g, &r.orders),
        r.speed_range,
        r.critical_energy,
    )
    .margin
}

/// The seed with every shaft and mesh 2 made 1e4 times stiffer than mesh 1's range: the
/// chain is two rigid bodies on mesh 1, J_a = I_D + I_P1 and J_b = I_G1 + I_P2 + (I_G2 +
/// I_L) (R_P2 / R_G2)^2 at gear 1, with w^2 = k s, s = R_P1^2 / J_a + R_G1^2 / J_b. Returns
/// the parameters and s.
fn two_inertia_reduction() -> (GearboxParams, f64) {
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
    (
        p,
        m1.radius_pinion.powi(2) / j_a + m1.radius_gear.powi(2) / j_b,
    )
}

/// Mode 1's forbidden pieces of mesh-1 stiffness against hand-computed excitation bands
/// (name, f per driver rpm): a band (lo, hi) of frequencies is forbidden for k in
/// ((2 pi lo)^2 / s, (2 pi hi)^2 / s), clipped to the searched range.
fn check_reduction(r: &IntervalRequest, expected_rays: &[(String, f64)]) {
    let (p, s) = two_inertia_reduction();
    let found = intervals(&p, r).unwrap();
    let k_of = |f: f64| (std::f64::consts::TAU * f).powi(2) / s;
    let [speed_lo, speed_hi] = [r.speed_range.min_rpm, r.speed_range.max_rpm];
    let pieces: Vec<_> = found.forbidden.iter().filter(|f| f.mode == 1).collect();
    let mut expected = 0;
    for (name, per_rpm) in expected_rays {
        let lo = k_of(0.95 * per_rpm * speed_lo).max(r.range[0]);
        let hi = k_of(1.05 * per_rpm * speed_hi).min(r.range[1]);
        if hi <= lo {
            assert!(pieces.iter().all(|f| &f.order != name), "{name} is outside");
            continue;
        }
        expected += 1;
        let piece = pieces
            .iter()
            .find(|f| &f.order == name)
            .unwrap_or_else(|| panic!("no piece for {name}: {pieces:?}"));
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
    assert_eq!(pieces.len(), expected, "{pieces:?}");
    // The stiff modes are far above every band: nothing else is forbidden.
    assert!(found.forbidden.iter().all(|f| f.mode == 1));
}

#[test]
fn a_two_inertia_reduction_has_its_hand_computed_bounds() {
    let (p, _) = two_inertia_reduction();
    let [m1, m2] = *p.validate().unwrap().meshes();
    // Mesh frequencies per driver rpm: z_p1 / 60 and z_p2 (z_p1 / z_g1) / 60.
    let f_m1 = f64::from(m1.teeth_pinion) / 60.0;
    let f_m2 = f_m1 / f64::from(m1.teeth_gear) * f64::from(m2.teeth_pinion);
    let mut rays = Vec::new();
    for (m, f) in [f_m1, f_m2].iter().enumerate() {
        for h in 1..=3 {
            let name = gearsweep::model::harmonic_name(h, &format!("f_m{}", m + 1));
            rays.push((name, f64::from(h) * f));
        }
    }
    let r = request(ParamKey::MeshStiffness(1), [1e5, 1e8], [780.0, 860.0], 3);
    check_reduction(&r, &rays);
}

#[test]
fn shaft_orders_sidebands_and_tooth_repeat_forbid_their_own_hand_computed_bands() {
    let (p, _) = two_inertia_reduction();
    let [m1, m2] = *p.validate().unwrap().meshes();
    let (zp1, zg1) = (f64::from(m1.teeth_pinion), f64::from(m1.teeth_gear));
    let (zp2, zg2) = (f64::from(m2.teeth_pinion), f64::from(m2.teeth_gear));
    // Per driver rpm: shaft speeds f_r1 = 1/60, f_r2 = f_r1 z_p1 / z_g1, f_r3 = f_r2 z_p2 / z_g2.
    let fr = [1.0 / 60.0, zp1 / zg1 / 60.0, zp1 / zg1 * zp2 / zg2 / 60.0];
    let fm = [zp1 * fr[0], zp2 * fr[1]];
    let gcd = |mut a: u32, mut b: u32| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        f64::from(a)
    };
    let tr = [
        fm[0] * gcd(m1.teeth_pinion, m1.teeth_gear) / (zp1 * zg1),
        fm[1] * gcd(m2.teeth_pinion, m2.teeth_gear) / (zp2 * zg2),
    ];
    let mut rays: Vec<(String, f64)> = Vec::new();
    for i in 0..2 {
        rays.push((format!("f_m{}", i + 1), fm[i]));
        rays.push((format!("2f_m{}", i + 1), 2.0 * fm[i]));
        rays.push((format!("f_tr{}", i + 1), tr[i]));
        for h in [1.0, 2.0] {
            let carrier = if h == 1.0 {
                format!("f_m{}", i + 1)
            } else {
                format!("2f_m{}", i + 1)
            };
            for s in [i, i + 1] {
                rays.push((format!("{carrier}-f_r{}", s + 1), h * fm[i] - fr[s]));
                rays.push((format!("{carrier}+f_r{}", s + 1), h * fm[i] + fr[s]));
            }
        }
    }
    for (s, f) in fr.iter().enumerate() {
        rays.push((format!("f_r{}", s + 1), *f));
        rays.push((format!("2f_r{}", s + 1), 2.0 * f));
    }
    let mut r = request(ParamKey::MeshStiffness(1), [2e4, 1e8], [780.0, 860.0], 2);
    r.orders = ExcitationOrders {
        mesh_harmonics: 2,
        shaft_orders: 2,
        sidebands: 1,
        tooth_repeat: true,
    };
    check_reduction(&r, &rays);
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

fn map_request(ranges: [[f64; 2]; 2], points: usize) -> MapRequest {
    MapRequest {
        keys: [ParamKey::MeshStiffness(1), ParamKey::MeshStiffness(2)],
        ranges,
        points,
        speed_range: SpeedRange::new(780.0, 860.0).unwrap(),
        margin: 0.05,
        orders: ExcitationOrders::mesh(3),
        critical_energy: 0.1,
        tolerance: 1e-9,
    }
}

#[test]
fn the_map_boundary_lies_where_the_one_key_intervals_end() {
    let base = Preset::Seed.params();
    let ranges = [[1.5e6, 1.5e7], [1.5e6, 1.5e7]];
    let map = margin_map(&base, &map_request(ranges, 15)).unwrap();
    assert!(!map.boundary.is_empty());
    let r = &map.request;
    // Every boundary point sits on a grid line, and the margin holds on one side of it and
    // not the other, within the tolerance along that line.
    let holds = |x: f64, y: f64| {
        let mut p = base.clone();
        p.set(r.keys[0], x);
        p.set(r.keys[1], y);
        let g = p.validate().unwrap();
        let m = analyse(&g).unwrap();
        critical_margin(&m, &excitations(&g, &r.orders), r.speed_range, 0.1).margin >= 0.05
    };
    let on = |v: f64, grid: &[f64]| grid.iter().any(|g| (v / g - 1.0).abs() < 1e-12);
    for [a, b] in &map.boundary {
        for [x, y] in [a, b] {
            let (step_x, step_y) = if on(*y, &map.y) {
                (1.0 + 1e-7, 1.0)
            } else {
                assert!(on(*x, &map.x), "({x}, {y}) is on no grid line");
                (1.0, 1.0 + 1e-7)
            };
            assert_ne!(
                holds(x / step_x, y / step_y),
                holds(x * step_x, y * step_y),
                "no change of the margin at ({x:.6e}, {y:.6e})"
            );
        }
    }
    // Along one grid row the boundary points are exactly the ends of the one-key safe
    // intervals of mesh 1's stiffness with mesh 2's held there: a second, independent
    // method (monotone bisection on the frequency curves).
    let j = 7;
    let mut held = base.clone();
    held.set(r.keys[1], map.y[j]);
    let mut one = request(r.keys[0], ranges[0], [780.0, 860.0], 3);
    one.tolerance = 1e-9;
    let found = intervals(&held, &one).unwrap();
    let ends: Vec<f64> = found
        .safe
        .iter()
        .flatten()
        .copied()
        .filter(|e| *e != ranges[0][0] && *e != ranges[0][1])
        .collect();
    let mut on_row: Vec<f64> = map
        .boundary
        .iter()
        .flatten()
        .filter(|p| p[1] == map.y[j])
        .map(|p| p[0])
        .collect();
    on_row.sort_by(f64::total_cmp);
    on_row.dedup_by(|a, b| (*a / *b - 1.0).abs() < 1e-12);
    assert_eq!(on_row.len(), ends.len(), "{on_row:?} vs {ends:?}");
    for (a, b) in on_row.iter().zip(&ends) {
        assert!((a / b - 1.0).abs() < 1e-7, "{a} vs {b}");
    }
    // The map names what forbids each forbidden node, and the base design's margin.
    for (row, limits) in map.margin.iter().zip(&map.limit) {
        for (m, l) in row.iter().zip(limits) {
            if *m < 0.05 {
                assert!(map.limits[*l].mode >= 1 && !map.limits[*l].order.is_empty());
            }
        }
    }
    assert_eq!(map.base, [4.62e6, 4.62e6]);
}

#[test]
fn a_study_intervals_section_is_answered_next_to_its_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    let data = dir.path().join("data");
    std::fs::write(
        &study,
        "[study]\nname = \"iv\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [8200.0]\n\
         [simulation]\nt_end = 0.5\n[analysis]\nspeed_range_rpm = [780.0, 860.0]\nsidebands = 1\n\
         [intervals]\nvary = [\"mesh1.stiffness\", \"mesh2.stiffness\"]\nmap_points = 9\n\
         range = { \"mesh1.stiffness\" = [2e6, 1e7] }\n",
    )
    .unwrap();
    let (s, d) = (study.to_str().unwrap(), data.to_str().unwrap());
    let run = |extra: &[&str]| {
        let mut args = vec!["run", s, "--out", d, "--quiet"];
        args.extend_from_slice(extra);
        std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
            .args(&args)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(data.join("intervals/intervals.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let first = &json["intervals"][0]["request"];
    assert_eq!(first["range"][0], 2e6);
    assert_eq!(first["orders"]["sidebands"], 1);
    assert_eq!(json["map"]["x"].as_array().unwrap().len(), 9);
    assert!(data.join("intervals/margin_map.png").is_file());
    // The folder is the dataset's: a resume goes on.
    assert!(run(&["--resume"]).status.success());
    // A key the frequencies are not monotone in: exit 2 naming the key and line, nothing
    // written.
    std::fs::write(
        &study,
        "[study]\nname = \"iv\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [8200.0]\n\
         [intervals]\nvary = [\"mesh1.kv_ratio\"]\n",
    )
    .unwrap();
    let fresh = dir.path().join("fresh");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args(["run", s, "--out", fresh.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 7") && err.contains("intervals.vary"),
        "{err}"
    );
    assert!(!fresh.exists());
}

#[test]
fn varied_keys_take_the_given_range_else_the_default_and_refuse_stray_ranges() {
    use gearsweep::command::intervals::varied_keys;
    use gearsweep::command::{CommandError, OptionStyle, RangeFault};
    let p = Preset::Seed.params();
    let (k1, k3) = (
        ParamKey::parse("shaft1.stiffness").unwrap(),
        ParamKey::parse("shaft3.stiffness").unwrap(),
    );
    let got = varied_keys(&p, &[k1, k3], &[(k3, [1e3, 9e4])]).unwrap();
    assert_eq!(got[0], (k1, gearsweep::intervals::default_range(&p, k1)));
    assert_eq!(got[1], (k3, [1e3, 9e4]));
    let stray = varied_keys(&p, &[k1], &[(k3, [1e3, 9e4])]).unwrap_err();
    assert!(matches!(
        stray,
        CommandError::Range {
            why: RangeFault::NotVaried,
            ..
        }
    ));
    assert!(stray.is_bad_input());
    assert!(stray
        .describe(OptionStyle::Keyword)
        .starts_with("ranges[\"shaft3.stiffness\"]: the key is not among the varied keys"));
    let twice = varied_keys(&p, &[k1], &[(k1, [1e3, 9e4]), (k1, [2e3, 8e4])]).unwrap_err();
    assert!(matches!(
        twice,
        CommandError::Range {
            why: RangeFault::Twice,
            ..
        }
    ));
    assert!(twice
        .describe(OptionStyle::Flag)
        .starts_with("--range shaft1.stiffness: given twice"));
}
