//! The excitations a resonance margin keeps natural frequencies away from. Each is a fixed
//! multiple of the driver speed (tooth counts fix every ratio), so each is one ray of the
//! Campbell diagram: its frequency per driver rpm.

use serde::Serialize;

use crate::model::{harmonic_name, CharacteristicFrequencies, FrequencyKind, Gearbox};

/// Most orders of any one family.
pub const MAX_ORDERS: u32 = 100;
/// Default mesh harmonics among the excitations.
pub const DEFAULT_MESH_HARMONICS: u32 = 5;

/// Which excitation orders count, for the margins, the intervals and the optimizer.
/// The default (mesh harmonics 1-5 only) is the margin of the seed and of the earlier
/// datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ExcitationOrders {
    /// Mesh harmonics h f_mi, h = 1..=mesh_harmonics, of both meshes (1-100, default 5).
    pub mesh_harmonics: u32,
    /// Shaft orders k f_rs, k = 1..=shaft_orders, of all three shafts (unbalance,
    /// misalignment: 1x, 2x; 0-100, default 0: none).
    pub shaft_orders: u32,
    /// Sidebands h f_mi +- k f_rs of every mesh harmonic by each of the mesh's two shafts,
    /// k = 1..=sidebands (eccentricity, runout; 0-100, default 0: none).
    pub sidebands: u32,
    /// The tooth-repeat frequency f_tr = f_m N_A / (z_p z_g) of each stage (a damaged tooth
    /// meeting the same mate; default false).
    pub tooth_repeat: bool,
}

impl Default for ExcitationOrders {
    fn default() -> Self {
        ExcitationOrders::mesh(5)
    }
}

/// Why a set of orders cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OrdersError {
    #[error("mesh harmonics {0}: give 1 to {MAX_ORDERS}")]
    MeshHarmonics(u32),
    #[error("shaft orders {0}: give 0 (none) to {MAX_ORDERS}")]
    ShaftOrders(u32),
    #[error("sidebands {0}: give 0 (none) to {MAX_ORDERS}")]
    Sidebands(u32),
}

impl ExcitationOrders {
    /// Mesh harmonics 1..=h only.
    pub fn mesh(h: u32) -> ExcitationOrders {
        ExcitationOrders {
            mesh_harmonics: h,
            shaft_orders: 0,
            sidebands: 0,
            tooth_repeat: false,
        }
    }

    /// The orders when every count is in range.
    pub fn checked(self) -> Result<ExcitationOrders, OrdersError> {
        if !(1..=MAX_ORDERS).contains(&self.mesh_harmonics) {
            return Err(OrdersError::MeshHarmonics(self.mesh_harmonics));
        }
        if self.shaft_orders > MAX_ORDERS {
            return Err(OrdersError::ShaftOrders(self.shaft_orders));
        }
        if self.sidebands > MAX_ORDERS {
            return Err(OrdersError::Sidebands(self.sidebands));
        }
        Ok(self)
    }

    /// What they are, for a summary line: "mesh harmonics 1-5, shaft orders 1-2, ...".
    pub fn describe(&self) -> String {
        let mut parts = vec![format!("mesh harmonics 1-{}", self.mesh_harmonics)];
        if self.shaft_orders > 0 {
            parts.push(format!("shaft orders 1-{}", self.shaft_orders));
        }
        match self.sidebands {
            0 => {}
            1 => parts.push("sidebands +-f_r".into()),
            k => parts.push(format!("sidebands +-(1-{k}) f_r")),
        }
        if self.tooth_repeat {
            parts.push("tooth repeat".into());
        }
        parts.join(", ")
    }
}

/// One excitation: a ray of the Campbell diagram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Excitation {
    /// Its order's name: `3f_m1`, `2f_r2`, `2f_m1-f_r2`, `f_tr1`.
    pub order: String,
    pub kind: FrequencyKind,
    /// Its frequency per driver rpm, Hz/rpm.
    pub hz_per_rpm: f64,
}

/// The excitations of `gearbox` for `orders`, mesh harmonics first.
pub fn excitations(gearbox: &Gearbox, orders: &ExcitationOrders) -> Vec<Excitation> {
    let cf = CharacteristicFrequencies::of(gearbox);
    let rpm = gearbox.driver_speed() * 60.0 / std::f64::consts::TAU;
    let mut out = Vec::new();
    let mut push = |order: String, kind, hz: f64| {
        out.push(Excitation {
            order,
            kind,
            hz_per_rpm: hz / rpm,
        })
    };
    for (i, fm) in cf.mesh_hz.iter().enumerate() {
        for h in 1..=orders.mesh_harmonics {
            let name = harmonic_name(h, &format!("f_m{}", i + 1));
            push(name, FrequencyKind::Mesh, f64::from(h) * fm);
        }
    }
    for (s, fr) in cf.rotational_hz.iter().enumerate() {
        for k in 1..=orders.shaft_orders {
            let name = harmonic_name(k, &format!("f_r{}", s + 1));
            push(name, FrequencyKind::Rotational, f64::from(k) * fr);
        }
    }
    // Mesh i is carried by shafts i + 1 (its pinion) and i + 2 (its gear).
    for (i, fm) in cf.mesh_hz.iter().enumerate() {
        for h in 1..=orders.mesh_harmonics {
            let carrier = harmonic_name(h, &format!("f_m{}", i + 1));
            for s in [i, i + 1] {
                for k in 1..=orders.sidebands {
                    let fr = f64::from(k) * cf.rotational_hz[s];
                    let shaft = harmonic_name(k, &format!("f_r{}", s + 1));
                    let hf = f64::from(h) * fm;
                    push(
                        format!("{carrier}-{shaft}"),
                        FrequencyKind::Sideband,
                        hf - fr,
                    );
                    push(
                        format!("{carrier}+{shaft}"),
                        FrequencyKind::Sideband,
                        hf + fr,
                    );
                }
            }
        }
    }
    if orders.tooth_repeat {
        for (i, f) in cf.tooth_repeat_hz.iter().enumerate() {
            push(format!("f_tr{}", i + 1), FrequencyKind::ToothRepeat, *f);
        }
    }
    out
}
