use gearsweep::model::{ContactSystem, ParamKey, Preset, N_STATE};
use gearsweep::orbit::{flow, flow_with_monodromy, ShootingOptions};
fn main() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, 50e-6);
    let g = p.validate().unwrap();
    let x0 = g.initial_state();
    let sys = ContactSystem::new(&g, 0.0, &x0);
    let o = ShootingOptions::default();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let (_, _, s) =
            flow_with_monodromy::<_, N_STATE, { N_STATE * (N_STATE + 1) }>(&sys, &x0, &o).unwrap();
        let tv = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        let (_, s2) = flow(&sys, &x0, &o).unwrap();
        println!(
            "variational {tv:.2} ms steps {} rhs {} events {}; plain {:.3} ms steps {}",
            s.steps,
            s.rhs_evals,
            s.events,
            t.elapsed().as_secs_f64() * 1e3,
            s2.steps
        );
    }
}
