use gearsweep::model::{Dof, ParamKey, Preset};
use gearsweep::nonlinear::contact_orbits;
use gearsweep::orbit::ShootingOptions;
use gearsweep::simulation::Signal;
fn main() {
    for b in [0.0, 10e-6, 50e-6, 100e-6] {
        let mut p = Preset::Seed.params();
        p.set(ParamKey::MeshBacklashBoth, b);
        let g = p.validate().unwrap();
        let t = std::time::Instant::now();
        let o = contact_orbits(
            &g,
            256,
            Signal::Speed(Dof::Load),
            &ShootingOptions::default(),
        )
        .unwrap();
        println!(
            "b={b:e} {:.1} ms orbits {}",
            t.elapsed().as_secs_f64() * 1e3,
            o.orbits.len()
        );
        for orb in &o.orbits {
            println!(
                "  {} DF {:?} stable {} |mu| {:.4} res {:?} events {} contact {:?}",
                orb.start,
                orb.steady.dynamic_factor,
                orb.multipliers.stable,
                orb.multipliers.max_modulus,
                orb.residuals
                    .iter()
                    .map(|r| format!("{r:.1e}"))
                    .collect::<Vec<_>>(),
                orb.events_per_period,
                orb.contact
            );
        }
        for a in &o.attempts {
            println!("  attempt {} {:?} {}", a.start, a.status, a.note);
        }
    }
}
