//! The gearbox's right-hand side for [`LANES`] gearboxes at once, component by component
//! across SIMD lanes ([`crate::solver::lanes`]): every lane is the arithmetic of
//! [`Gearbox::derivative`] for its own gearbox, in the same order, so that lanes give the
//! single runs' bits.
//!
//! It takes the gearboxes whose meshes are sinusoidal, time- or rotation-phased, without
//! backlash or gear errors, under any torque history, driver and load model (those are
//! evaluated lane by lane, then the chain's equations (5)-(10) for all lanes at once).

use std::f64::consts::TAU;

use super::{Gearbox, MeshPhase, N_DOF, N_STATE};
use crate::model::cycles::cos_cycles;
use crate::model::DriverModel;
use crate::solver::lanes::{LaneSystem, Lanes, LANES};

const L: usize = LANES;

/// The pinions' angles in the state: mesh 1's pinion P1, mesh 2's P2 (the chain is fixed).
const PINIONS: [usize; 2] = [1, 3];

/// A parameter per lane.
type PerLane = [f64; L];

/// [`LANES`] gearboxes' parameters, lane by lane.
pub struct GearboxLanes<'a> {
    gearboxes: [&'a Gearbox; L],
    mean: [PerLane; 2],
    variation: [PerLane; 2],
    frequency_hz: [PerLane; 2],
    /// Pinion teeth, for a phase that follows the rotation (`rotating`).
    teeth_pinion: [PerLane; 2],
    rotating: [[bool; L]; 2],
    radius_pinion: [PerLane; 2],
    radius_gear: [PerLane; 2],
    mesh_damping: [PerLane; 2],
    shaft_stiffness: [PerLane; 3],
    shaft_damping: [PerLane; 3],
    inv_inertia: [PerLane; N_DOF],
    /// The seed's form in every lane: constant torques, nothing to evaluate per lane.
    constant_torques: bool,
    /// Those constant driver and load torques, N m.
    constant: (PerLane, PerLane),
    /// Sinusoidal (or constant) torque histories with a torque driver and load in every
    /// lane: evaluated for all lanes at once.
    sines: Option<SineTorques>,
}

/// Driver and load torques T_0 (1 + a sin(2 pi f t + phi)) of every lane (a = 0 for a
/// constant history, which gives exactly 1), computed as `TorqueProfile::factor` and
/// `Gearbox::torques` compute them, in the same order, for all lanes at once (the
/// sinusoid's cosine was a quarter of a torque-history sweep, lane by lane).
struct SineTorques {
    /// T_0 of the driver and the load, N m.
    torque: [PerLane; 2],
    /// a, 1.
    amplitude: [PerLane; 2],
    /// f, Hz.
    frequency_hz: [PerLane; 2],
    /// phi / 2 pi, cycles.
    phase_cycles: [PerLane; 2],
}

impl SineTorques {
    /// The lanes' torques as sinusoids, where every lane's driver and load are torques
    /// whose histories are sinusoids or constant.
    fn of(gearboxes: &[&Gearbox; L]) -> Option<SineTorques> {
        use super::{LoadModel, TorqueProfile};
        let sine = |p: &TorqueProfile| match *p {
            TorqueProfile::Constant => Some((0.0, 0.0, 0.0)),
            TorqueProfile::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
            } => Some((amplitude, frequency_hz, phase_rad / TAU)),
            _ => None,
        };
        let mut s = SineTorques {
            torque: [[0.0; L]; 2],
            amplitude: [[0.0; L]; 2],
            frequency_hz: [[0.0; L]; 2],
            phase_cycles: [[0.0; L]; 2],
        };
        for (l, g) in gearboxes.iter().enumerate() {
            if g.driver_model != DriverModel::Torque || g.load_model != LoadModel::Torque {
                return None;
            }
            let sides = [
                (&g.loading.driver, g.driver_torque),
                (&g.loading.load, g.load_torque),
            ];
            for (side, (profile, torque)) in sides.into_iter().enumerate() {
                let (a, f, phase) = sine(profile)?;
                s.torque[side][l] = torque;
                s.amplitude[side][l] = a;
                s.frequency_hz[side][l] = f;
                s.phase_cycles[side][l] = phase;
            }
        }
        Some(s)
    }

    /// Driver and load torque of every lane at times `t`, N m.
    #[inline(always)]
    fn at(&self, t: &PerLane) -> [PerLane; 2] {
        let mut out = [[0.0; L]; 2];
        for (side, o) in out.iter_mut().enumerate() {
            for l in 0..L {
                let phase = self.frequency_hz[side][l] * t[l] + self.phase_cycles[side][l] - 0.25;
                let factor = 1.0 + self.amplitude[side][l] * cos_cycles(phase);
                o[l] = self.torque[side][l] * factor;
            }
        }
        out
    }
}

impl<'a> GearboxLanes<'a> {
    /// Whether `g` runs in a lane: sinusoidal meshes, no backlash, no errors.
    pub fn takes(g: &Gearbox) -> bool {
        g.has_smooth_meshes()
    }

    /// The lanes of `gearboxes`, each of which [`Self::takes`].
    pub fn new(gearboxes: [&'a Gearbox; L]) -> GearboxLanes<'a> {
        assert!(gearboxes.iter().all(|g| Self::takes(g)));
        for g in gearboxes {
            assert_eq!(
                g.meshes.map(|m| m.pinion.index()),
                PINIONS,
                "the chain's pinions"
            );
        }
        let lanes =
            |f: &dyn Fn(&Gearbox) -> f64| -> PerLane { std::array::from_fn(|l| f(gearboxes[l])) };
        let mesh = |f: &dyn Fn(&super::Mesh) -> f64| [0, 1].map(|i| lanes(&|g| f(&g.meshes[i])));
        let shaft =
            |f: &dyn Fn(&super::Shaft) -> f64| [0, 1, 2].map(|i| lanes(&|g| f(&g.shafts[i])));
        GearboxLanes {
            gearboxes,
            mean: mesh(&|m| m.mean_stiffness),
            variation: mesh(&|m| m.variation),
            frequency_hz: mesh(&|m| m.frequency_hz),
            teeth_pinion: mesh(&|m| f64::from(m.teeth_pinion)),
            rotating: [0, 1].map(|i| {
                std::array::from_fn(|l| gearboxes[l].meshes[i].phase == MeshPhase::Rotation)
            }),
            radius_pinion: mesh(&|m| m.radius_pinion),
            radius_gear: mesh(&|m| m.radius_gear),
            mesh_damping: mesh(&|m| m.damping),
            shaft_stiffness: shaft(&|s| s.stiffness),
            shaft_damping: shaft(&|s| s.damping),
            inv_inertia: std::array::from_fn(|i| lanes(&|g| g.inv_inertia()[i])),
            constant_torques: gearboxes.iter().all(|g| g.is_periodic()),
            constant: (lanes(&|g| g.driver_torque), lanes(&|g| g.load_torque)),
            sines: SineTorques::of(&gearboxes),
        }
    }

    /// Driver and load torque of every lane, as `Gearbox::derivative` takes them.
    #[inline(always)]
    fn torques(&self, t: &PerLane, x: &Lanes<N_STATE, L>) -> (PerLane, PerLane) {
        if self.constant_torques {
            return self.constant;
        }
        if let Some(sines) = &self.sines {
            let [td, tl] = sines.at(t);
            return (td, tl);
        }
        let mut td = [0.0; L];
        let mut tl = [0.0; L];
        for l in 0..L {
            (td[l], tl[l]) = self.gearboxes[l].torques(t[l], x[N_DOF][l], x[2 * N_DOF - 1][l]);
        }
        (td, tl)
    }
}

impl LaneSystem<N_STATE, L> for GearboxLanes<'_> {
    #[inline(always)]
    fn rhs_lanes(&self, t: &PerLane, x: &Lanes<N_STATE, L>) -> Lanes<N_STATE, L> {
        let (td, tl) = self.torques(t, x);
        let mut d = [[0.0; L]; N_STATE];
        for l in 0..L {
            // Gearbox::mesh_stiffness: km + kv s(phase), s = -cos for the sinusoid; the phase
            // f_m t, plus z_p q_p / 2 pi when it follows the rotation (Mesh::phase_cycles).
            // A plain loop, not array::map: its closure, left out of line, ran per element
            // compiled for the baseline (13 % of a sweep once other code moved the inlining).
            let mut k = [0.0; 2];
            for (i, k) in k.iter_mut().enumerate() {
                let timed = self.frequency_hz[i][l] * t[l];
                let pinion = x[PINIONS[i]][l];
                let phase = match self.rotating[i][l] {
                    true => timed + self.teeth_pinion[i][l] * pinion / TAU,
                    false => timed,
                };
                *k = self.mean[i][l] + self.variation[i][l] * -cos_cycles(phase);
            }
            let (rp, rg, cm) = (&self.radius_pinion, &self.radius_gear, &self.mesh_damping);
            // derivative_with, e = 0: the same subtraction of the (zero) error.
            let w1 = k[0] * (rp[0][l] * x[1][l] - rg[0][l] * x[2][l] - 0.0)
                + cm[0][l] * (rp[0][l] * x[7][l] - rg[0][l] * x[8][l]);
            let w2 = k[1] * (rp[1][l] * x[3][l] - rg[1][l] * x[4][l] - 0.0)
                + cm[1][l] * (rp[1][l] * x[9][l] - rg[1][l] * x[10][l]);
            let (sk, sc) = (&self.shaft_stiffness, &self.shaft_damping);
            let tau1 = sk[0][l] * (x[0][l] - x[1][l]) + sc[0][l] * (x[6][l] - x[7][l]);
            let tau2 = sk[1][l] * (x[2][l] - x[3][l]) + sc[1][l] * (x[8][l] - x[9][l]);
            let tau3 = sk[2][l] * (x[4][l] - x[5][l]) + sc[2][l] * (x[10][l] - x[11][l]);
            let inv = &self.inv_inertia;
            for i in 0..N_DOF {
                d[i][l] = x[N_DOF + i][l];
            }
            d[6][l] = (td[l] - tau1) * inv[0][l];
            d[7][l] = (tau1 - w1 * rp[0][l]) * inv[1][l];
            d[8][l] = (w1 * rg[0][l] - tau2) * inv[2][l];
            d[9][l] = (tau2 - w2 * rp[1][l]) * inv[3][l];
            d[10][l] = (w2 * rg[1][l] - tau3) * inv[4][l];
            d[11][l] = (tau3 - tl[l]) * inv[5][l];
        }
        for (l, g) in self.gearboxes.iter().enumerate() {
            // Gearbox::hold_prescribed_driver.
            if g.driver_model == DriverModel::PrescribedSpeed {
                d[0][l] = 0.0;
                d[N_DOF][l] = 0.0;
            }
        }
        d
    }
}
