//! The validated six-DOF torsional model of the seed paper (sections 2-4, eqs. 1-16).
//!
//! The solver integrates the deviation `q = theta - theta_rigid(t)` from the nominal rigid-body
//! rotation rather than the absolute angles. Because the rigid-body mode stretches no shaft and
//! deflects no mesh, `K(t) u = 0` and `C u = 0`, so `q` obeys exactly the same equations
//! I q'' + C q' + K(t) q = T (14). This is a change of variables, not an approximation: the
//! absolute angles grow by thousands of radians over a run, and a relative tolerance on them
//! would swamp the micro-radian deflections that carry the dynamics.

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

use super::dof::Dof;
use super::flank::{Contact, ContactPattern};
use super::gear_errors::GearErrors;
use super::iso6336::IsoStiffness;
use super::loads::{DriverModel, LoadModel, Loading, MeshPhase};
use super::mesh_shape::{MeshShape, ShapeContact};
use super::params::GearboxParams;
use super::stage::StageData;
use super::tooth_geometry::StageContact;

/// Degrees of freedom: driver, pinion 1, gear 1, pinion 2, gear 2, load.
pub const N_DOF: usize = 6;
/// State size: six angle deviations (rad) then six speed deviations (rad/s).
pub const N_STATE: usize = 2 * N_DOF;

pub type State = SVector<f64, N_STATE>;
pub type DofVector = SVector<f64, N_DOF>;
pub type DofMatrix = SMatrix<f64, N_DOF, N_DOF>;
pub type StateMatrix = SMatrix<f64, N_STATE, N_STATE>;

/// A flexible shaft between two DOFs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Shaft {
    pub from: Dof,
    pub to: Dof,
    /// Torsional stiffness, N m/rad.
    pub stiffness: f64,
    /// Torsional damping, N m s/rad.
    pub damping: f64,
}

impl Shaft {
    /// Torque carried by the shaft, N m (positive when `from` leads `to`).
    #[inline]
    pub fn torque(&self, q: &[f64], v: &[f64]) -> f64 {
        let (a, b) = (self.from.index(), self.to.index());
        self.stiffness * (q[a] - q[b]) + self.damping * (v[a] - v[b])
    }
}

/// One gear stage: the mesh between a pinion and its gear.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mesh {
    pub pinion: Dof,
    pub gear: Dof,
    pub teeth_pinion: u32,
    pub teeth_gear: u32,
    /// Pitch radius of the pinion, m (module * z / 2).
    pub radius_pinion: f64,
    /// Pitch radius of the gear, m.
    pub radius_gear: f64,
    /// Mean mesh stiffness km, N/m.
    pub mean_stiffness: f64,
    /// The shape's scale, N/m: k = km + variation * s(phase). kv for the sinusoid and the
    /// rectangle; km itself for the contact length, whose variation comes from the geometry
    /// (s = L / L_mean - 1). [`Mesh::stiffness_extremes`] gives the range either way.
    pub variation: f64,
    /// Mesh frequency f_m = z_p n_p / 60 (seed eq. 4), Hz.
    pub frequency_hz: f64,
    /// Viscous mesh damping c = 2 zeta sqrt(km m_e), m_e = 1 / (R_p^2/I_p + R_g^2/I_g), N s/m
    /// (0 for the seed).
    pub damping: f64,
    /// How the stiffness is phased.
    pub phase: MeshPhase,
    /// Its shape over a cycle, and the contact ratios and series length the shape uses.
    pub shape: MeshShape,
    pub contact: ShapeContact,
    /// The stage's contact geometry, when a shape or the stiffness source needed it.
    pub geometry: Option<StageContact>,
    /// The ISO 6336-1 stiffness km came from, with every factor (mesh_stiffness = iso6336).
    pub iso: Option<IsoStiffness>,
    /// Backlash b, m: the teeth are apart for -b < delta - e < 0 (0: always in contact).
    pub backlash: f64,
}

impl Mesh {
    /// The least and the largest stiffness over a mesh cycle, N/m, for every shape
    /// ([`MeshShape::extremes`]).
    pub fn stiffness_extremes(&self) -> (f64, f64) {
        let (lo, hi) = self.shape.extremes(&self.contact);
        (
            self.mean_stiffness + self.variation * lo,
            self.mean_stiffness + self.variation * hi,
        )
    }

    /// Mesh stiffness k(t) = km - kv cos(2 pi f_m t) (seed eq. 3) at the nominal phase, N/m.
    #[inline]
    pub fn stiffness(&self, t: f64) -> f64 {
        self.mean_stiffness
            + self.variation * self.shape.value(self.frequency_hz * t, &self.contact)
    }

    /// Mesh phase in cycles: f_m t, plus z_p q_p / 2 pi when it follows the rotation.
    #[inline(always)]
    fn phase_cycles(&self, t: f64, q: &[f64]) -> f64 {
        match self.phase {
            MeshPhase::Time => self.frequency_hz * t,
            MeshPhase::Rotation => {
                self.frequency_hz * t
                    + f64::from(self.teeth_pinion) * q[self.pinion.index()] / std::f64::consts::TAU
            }
        }
    }

    /// Mesh stiffness under the mesh's phase policy, N/m.
    #[inline(always)]
    pub fn stiffness_at(&self, t: f64, q: &[f64]) -> f64 {
        self.mean_stiffness
            + self.variation * self.shape.value(self.phase_cycles(t, q), &self.contact)
    }

    /// d k / d q_p: nonzero only when the phase follows the rotation, N/m per rad.
    fn stiffness_slope(&self, t: f64, q: &[f64]) -> f64 {
        match self.phase {
            MeshPhase::Time => 0.0,
            MeshPhase::Rotation => {
                // d phase / d q_p = z_p / 2 pi.
                self.variation
                    * self.shape.slope(self.phase_cycles(t, q), &self.contact)
                    * f64::from(self.teeth_pinion)
                    / std::f64::consts::TAU
            }
        }
    }

    /// Deflection along the line of action, delta = R_p theta_p - R_g theta_g (seed eq. 2), m.
    #[inline]
    pub fn deflection(&self, q: &[f64]) -> f64 {
        self.radius_pinion * q[self.pinion.index()] - self.radius_gear * q[self.gear.index()]
    }

    /// Unit-deflection vector g with delta = g . q; the mesh adds k g g^T to K.
    pub(crate) fn deflection_vector(&self) -> DofVector {
        let mut g = DofVector::zeros();
        g[self.pinion.index()] = self.radius_pinion;
        g[self.gear.index()] = -self.radius_gear;
        g
    }

    /// Greatest common factor of the tooth counts, N_A (Winterton).
    pub fn common_factor(&self) -> u32 {
        gcd(self.teeth_pinion, self.teeth_gear)
    }
}

/// A gearbox whose parameters have all been checked. Built only by
/// [`GearboxParams::validate`], so every method may assume physical values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gearbox {
    params: GearboxParams,
    /// Inertias in DOF order, kg m^2.
    pub(super) inertia: [f64; N_DOF],
    pub(super) shafts: [Shaft; 3],
    pub(super) meshes: [Mesh; 2],
    /// Driver torque T_D = P / omega_D, N m.
    pub(super) driver_torque: f64,
    /// Load torque T_L balancing T_D through the overall ratio, N m.
    pub(super) load_torque: f64,
    /// Torque histories: T_D(t) = driver_torque * loading.driver.factor(t), likewise T_L.
    pub(super) loading: Loading,
    /// Driver speed, rad/s.
    pub(super) driver_speed: f64,
    #[serde(skip)]
    inv_inertia: [f64; N_DOF],
    /// Which right-hand side the gearbox's model choices allow (decided once, so the hot
    /// path checks no policy term by term).
    #[serde(skip)]
    form: RhsForm,
    /// True when a mesh has backlash: the mesh force is piecewise ([`super::contact`]).
    #[serde(skip)]
    pub(super) has_backlash: bool,
    /// Gear errors, when any (shared: a gearbox is cloned per run).
    #[serde(skip)]
    errors: Option<std::sync::Arc<GearErrors>>,
    pub(super) driver_model: DriverModel,
    pub(super) load_model: LoadModel,
    /// Induction motor: synchronous speed w_s = w_0 / (1 - s), rad/s.
    pub(super) synchronous_speed: f64,
    /// Fan: speed exponent n and nominal load speed w_L0, rad/s.
    pub(super) speed_exponent: f64,
    pub(super) load_speed: f64,
}

impl Gearbox {
    pub(crate) fn from_valid_params(p: GearboxParams, stages: [StageData; 2]) -> Gearbox {
        let module_m = p.module_mm * 1e-3;
        let teeth = p.teeth.map(|z| z as u32);
        let radius = teeth.map(|z| module_m * f64::from(z) / 2.0);
        let shaft = |i: usize, from, to| Shaft {
            from,
            to,
            stiffness: p.shafts[i].stiffness,
            damping: p.shafts[i].damping,
        };
        let driver_speed = p.speed_rpm * std::f64::consts::TAU / 60.0;
        let pinion2_rpm = p.speed_rpm * f64::from(teeth[0]) / f64::from(teeth[1]);
        let mesh = |i: usize, pinion, gear, pinion_rpm: f64| {
            let (zp, zg) = (teeth[2 * i], teeth[2 * i + 1]);
            let frequency_hz = f64::from(zp) * pinion_rpm / 60.0;
            Mesh {
                pinion,
                gear,
                teeth_pinion: zp,
                teeth_gear: zg,
                radius_pinion: radius[2 * i],
                radius_gear: radius[2 * i + 1],
                mean_stiffness: p.meshes[i].stiffness,
                // The contact length's shape is relative to km itself.
                variation: if p.models.mesh_shape.uses_kv() {
                    p.meshes[i].kv_ratio * p.meshes[i].stiffness
                } else {
                    p.meshes[i].stiffness
                },
                frequency_hz,
                damping: {
                    let (ip, ig) = (p.inertia[2 * i + 1], p.inertia[2 * i + 2]);
                    let (rp, rg) = (radius[2 * i], radius[2 * i + 1]);
                    let m_e = 1.0 / (rp * rp / ip + rg * rg / ig);
                    2.0 * p.meshes[i].damping_ratio * (p.meshes[i].stiffness * m_e).sqrt()
                },
                phase: p.models.mesh_phase,
                shape: p.models.mesh_shape,
                contact: ShapeContact {
                    profile_ratio: stages[i].contact.map_or(0.0, |c| c.profile_ratio),
                    overlap_ratio: stages[i].contact.map_or(0.0, |c| c.overlap_ratio),
                    fourier_terms: p.fourier_terms as u32,
                },
                geometry: stages[i].contact,
                iso: stages[i].iso,
                backlash: p.meshes[i].backlash,
            }
        };
        let meshes = [
            mesh(0, Dof::Pinion1, Dof::Gear1, p.speed_rpm),
            mesh(1, Dof::Pinion2, Dof::Gear2, pinion2_rpm),
        ];
        let driver_torque = p.power_w / driver_speed;
        let ratio = (f64::from(teeth[1]) * f64::from(teeth[3]))
            / (f64::from(teeth[0]) * f64::from(teeth[2]));
        let gear_speeds = [
            driver_speed,
            driver_speed * f64::from(teeth[0]) / f64::from(teeth[1]),
            driver_speed * f64::from(teeth[0]) / f64::from(teeth[1]),
            driver_speed / ratio,
        ];
        let errors =
            GearErrors::from_params(&p.errors, teeth, gear_speeds).map(std::sync::Arc::new);
        Gearbox {
            inertia: p.inertia,
            inv_inertia: p.inertia.map(|i| 1.0 / i),
            shafts: [
                shaft(0, Dof::Driver, Dof::Pinion1),
                shaft(1, Dof::Gear1, Dof::Pinion2),
                shaft(2, Dof::Gear2, Dof::Load),
            ],
            meshes,
            driver_torque,
            load_torque: driver_torque * ratio,
            form: RhsForm::of(&p, errors.is_none()),
            has_backlash: p.meshes.iter().any(|m| m.backlash > 0.0),
            errors,
            driver_model: p.models.driver,
            load_model: p.models.load,
            synchronous_speed: driver_speed / (1.0 - p.rated_slip),
            speed_exponent: p.speed_exponent,
            load_speed: driver_speed / ratio,
            loading: p.loading.clone(),
            driver_speed,
            params: p,
        }
    }

    /// 1 / inertia in DOF order, kg^-1 m^-2 (the right-hand side's factors).
    pub(super) fn inv_inertia(&self) -> &[f64; N_DOF] {
        &self.inv_inertia
    }

    /// True when the system is time-periodic with the meshes' shared period: time-phased meshes,
    /// constant torques, no gear errors, torque driver and load (the seed's form), so Floquet
    /// analysis and shooting apply.
    pub fn is_periodic(&self) -> bool {
        self.form == RhsForm::Seed
    }

    /// The parameters this gearbox was built from (km resolved where validation derived it).
    pub fn params(&self) -> &GearboxParams {
        &self.params
    }

    /// Inertias in DOF order, kg m^2.
    pub fn inertia(&self) -> &[f64; N_DOF] {
        &self.inertia
    }

    /// The three shafts: driver-pinion 1, gear 1-pinion 2, gear 2-load.
    pub fn shafts(&self) -> &[Shaft; 3] {
        &self.shafts
    }

    /// The two meshes: stage 1, stage 2.
    pub fn meshes(&self) -> &[Mesh; 2] {
        &self.meshes
    }

    /// Driver torque T_D = P / omega_D at the operating point, N m.
    pub fn driver_torque(&self) -> f64 {
        self.driver_torque
    }

    /// Load torque T_L balancing T_D through the overall ratio, N m.
    pub fn load_torque(&self) -> f64 {
        self.load_torque
    }

    /// Driver and load torque histories (multiples of the operating torques).
    pub fn loading(&self) -> &Loading {
        &self.loading
    }

    /// Driver speed at the operating point, rad/s.
    pub fn driver_speed(&self) -> f64 {
        self.driver_speed
    }

    /// The model policies the gearbox was built with.
    pub fn models(&self) -> &super::choices::Models {
        &self.params.models
    }

    /// Overall speed-reduction ratio omega_driver / omega_load.
    pub fn overall_ratio(&self) -> f64 {
        let [m1, m2] = &self.meshes;
        (m1.radius_gear * m2.radius_gear) / (m1.radius_pinion * m2.radius_pinion)
    }

    /// Rigid-body mode u (driver entry 1): the kinematic speed ratios of every DOF.
    pub fn rigid_body_mode(&self) -> DofVector {
        let [m1, m2] = &self.meshes;
        let r1 = m1.radius_pinion / m1.radius_gear;
        let r2 = r1 * m2.radius_pinion / m2.radius_gear;
        DofVector::from([1.0, 1.0, r1, r1, r2, r2])
    }

    /// Nominal speed of every DOF at the operating point, rad/s.
    pub fn nominal_speeds(&self) -> DofVector {
        self.rigid_body_mode() * self.driver_speed
    }

    /// External torque vector T = [T_D, 0, 0, 0, 0, -T_L] (seed eq. 16), N m.
    pub fn torque_vector(&self) -> DofVector {
        DofVector::from([self.driver_torque, 0.0, 0.0, 0.0, 0.0, -self.load_torque])
    }

    /// Inertia matrix I (seed eq. 11).
    pub fn mass_matrix(&self) -> DofMatrix {
        DofMatrix::from_diagonal(&DofVector::from(self.inertia))
    }

    /// Shaft damping matrix C (seed eq. 12).
    pub fn damping_matrix(&self) -> DofMatrix {
        let mut c = self.assemble_shafts(|s| s.damping);
        for m in &self.meshes {
            let g = m.deflection_vector();
            c += g * g.transpose() * m.damping;
        }
        c
    }

    /// Stiffness matrix K(t): shafts plus both meshes at time t (seed eqs. 1-3, 13).
    pub fn stiffness_matrix(&self, t: f64) -> DofMatrix {
        self.stiffness_with(|m| m.stiffness(t))
    }

    /// Stiffness matrix with both meshes at their mean stiffness km.
    pub fn mean_stiffness_matrix(&self) -> DofMatrix {
        self.stiffness_with(|m| m.mean_stiffness)
    }

    fn stiffness_with(&self, mesh_k: impl Fn(&Mesh) -> f64) -> DofMatrix {
        let mut k = self.assemble_shafts(|s| s.stiffness);
        for m in &self.meshes {
            let g = m.deflection_vector();
            k += g * g.transpose() * mesh_k(m);
        }
        k
    }

    fn assemble_shafts(&self, value: impl Fn(&Shaft) -> f64) -> DofMatrix {
        let mut m = DofMatrix::zeros();
        for s in &self.shafts {
            let (a, b, v) = (s.from.index(), s.to.index(), value(s));
            m[(a, a)] += v;
            m[(b, b)] += v;
            m[(a, b)] -= v;
            m[(b, a)] -= v;
        }
        m
    }

    /// First-order state matrix A(t) with x' = A(t) x + b:
    /// [[0, 1], [-I^-1 K(t), -I^-1 C]]. It is also the exact Jacobian of [`Self::derivative`].
    pub fn state_matrix(&self, t: f64) -> StateMatrix {
        self.state_matrix_for(&self.stiffness_matrix(t))
    }

    /// State matrix of the mean-stiffness (time-invariant) system.
    pub(crate) fn mean_state_matrix(&self) -> StateMatrix {
        self.state_matrix_for(&self.mean_stiffness_matrix())
    }

    fn state_matrix_for(&self, k: &DofMatrix) -> StateMatrix {
        self.state_matrix_with(k, &self.damping_matrix())
    }

    fn state_matrix_with(&self, k: &DofMatrix, c: &DofMatrix) -> StateMatrix {
        let inv_m = DofMatrix::from_diagonal(&DofVector::from(self.inv_inertia));
        let mut a = StateMatrix::zeros();
        a.fixed_view_mut::<N_DOF, N_DOF>(0, N_DOF)
            .copy_from(&DofMatrix::identity());
        a.fixed_view_mut::<N_DOF, N_DOF>(N_DOF, 0)
            .copy_from(&(-inv_m * k));
        a.fixed_view_mut::<N_DOF, N_DOF>(N_DOF, N_DOF)
            .copy_from(&(-inv_m * c));
        a
    }

    /// Constant part b = [0, I^-1 T] of the state equation.
    pub fn forcing_vector(&self) -> State {
        let mut b = State::zeros();
        let t = self.torque_vector();
        for i in 0..N_DOF {
            b[N_DOF + i] = t[i] * self.inv_inertia[i];
        }
        b
    }

    /// Dynamic mesh force W_i = k_i(t) (delta_i - e_i) (seed eq. 1, with the transmission
    /// error e_i of the gear errors) of mesh `index` (0 or 1), N.
    #[inline]
    pub fn mesh_force(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        let m = &self.meshes[index];
        self.mesh_stiffness(index, t, q) * (m.deflection(q) - self.transmission_error(index, t, q))
    }

    /// Stiffness of mesh `index` at (t, q): its shape and phase, times the local fault factor
    /// while a faulty tooth is in contact, N/m.
    #[inline]
    pub fn mesh_stiffness(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        self.meshes[index].stiffness_at(t, q) * self.fault_factor(index, t, q)
    }

    /// The local fault factor of mesh `index` at (t, q) (1 without faults).
    #[inline]
    pub(super) fn fault_factor(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        match &self.errors {
            None => 1.0,
            Some(e) => {
                let m = &self.meshes[index];
                e.meshes[index].fault_factor(t, q[m.pinion.index()], q[m.gear.index()])
            }
        }
    }

    /// The whole tooth force of mesh `index` in state `x`: the elastic force
    /// [`Self::mesh_force`] plus the mesh damper's c_i d(delta_i)/dt, N; with backlash, the
    /// force of the flank in contact (0 while the teeth are apart).
    #[inline]
    pub fn tooth_force(&self, index: usize, t: f64, x: &State) -> f64 {
        let m = &self.meshes[index];
        let (q, v) = x.as_slice().split_at(N_DOF);
        if m.backlash > 0.0 {
            let stretch = self.stretch(index, t, q);
            let contact = Contact::of(stretch, m.backlash);
            return contact.force(
                self.mesh_stiffness(index, t, q),
                stretch,
                m.deflection(v),
                m.damping,
                m.backlash,
            );
        }
        self.mesh_force(index, t, q) + m.damping * m.deflection(v)
    }

    /// Transmission error e_i of mesh `index` from the gear errors, m (0 without errors).
    #[inline]
    pub(crate) fn transmission_error(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        match &self.errors {
            None => 0.0,
            Some(e) => {
                let m = &self.meshes[index];
                e.meshes[index].error(t, q[m.pinion.index()], q[m.gear.index()])
            }
        }
    }

    /// True when the gears have errors.
    pub fn has_errors(&self) -> bool {
        self.errors.is_some()
    }

    /// True when the mesh forces are smooth: sinusoidal stiffness, no backlash, no gear
    /// errors (what SIMD lanes take, and where the forces' content is set by the meshes).
    pub(crate) fn has_smooth_meshes(&self) -> bool {
        !self.has_backlash()
            && !self.has_errors()
            && self.meshes.iter().all(|m| m.shape == MeshShape::Sinusoid)
    }

    /// Driver and load torque at time t, N m.
    #[inline]
    pub(crate) fn torques_at(&self, t: f64) -> (f64, f64) {
        (
            self.driver_torque * self.loading.driver.factor(t),
            self.load_torque * self.loading.load.factor(t),
        )
    }

    /// Driver and load torque at time t with the driver and load speed deviations `v_d`,
    /// `v_l` (the speed characteristics of an induction motor and a fan), N m. A prescribed
    /// speed driver's torque is not an input: 0 here.
    #[inline]
    pub fn torques(&self, t: f64, v_d: f64, v_l: f64) -> (f64, f64) {
        let (mut td, mut tl) = self.torques_at(t);
        match self.driver_model {
            DriverModel::Torque => {}
            DriverModel::InductionMotor => {
                let ws = self.synchronous_speed;
                td *= (ws - (self.driver_speed + v_d)) / (ws - self.driver_speed);
            }
            DriverModel::PrescribedSpeed => td = 0.0,
        }
        if self.load_model == LoadModel::Fan {
            tl *= ((self.load_speed + v_l) / self.load_speed).powf(self.speed_exponent);
        }
        (td, tl)
    }

    /// [d T_D / d v_d, d T_L / d v_l] at (t, v_l), N m s/rad (the motor's is constant).
    fn torque_slopes(&self, t: f64, v_l: f64) -> [f64; 2] {
        let (td, tl) = self.torques_at(t);
        let d = match self.driver_model {
            DriverModel::InductionMotor => -td / (self.synchronous_speed - self.driver_speed),
            _ => 0.0,
        };
        let l = match self.load_model {
            LoadModel::Fan => {
                let n = self.speed_exponent;
                tl * n * ((self.load_speed + v_l) / self.load_speed).powf(n - 1.0) / self.load_speed
            }
            LoadModel::Torque => 0.0,
        };
        [d, l]
    }

    /// Exact Jacobian of [`Self::derivative`] at (t, x), on the contact piece the state is in.
    pub(crate) fn jacobian_at(&self, t: f64, x: &State) -> StateMatrix {
        self.jacobian_in(t, x, self.contact_at(t, x))
    }

    /// Exact Jacobian of [`Self::derivative_in`] on the contact piece `contact`: the state
    /// matrix with the engaged meshes' stiffness at their phase (a mesh apart adds neither
    /// stiffness nor damping), plus, when the phase follows the rotation, the term
    /// (stretch) dk/dq_p from the stiffness moving with the pinion angle.
    pub(crate) fn jacobian_in(&self, t: f64, x: &State, contact: ContactPattern) -> StateMatrix {
        let q = &x.as_slice()[..N_DOF];
        let mut k = self.assemble_shafts(|s| s.stiffness);
        let mut c = self.assemble_shafts(|s| s.damping);
        for (index, m) in self.meshes.iter().enumerate() {
            let Some(offset) = contact[index].offset(m.backlash) else {
                continue;
            };
            let g = m.deflection_vector();
            c += g * g.transpose() * m.damping;
            let km = self.mesh_stiffness(index, t, q);
            k += g * g.transpose() * km;
            // W = k(q_p) (delta - e + offset): dW/dq_p gains that stretch times dk/dq_p; it
            // acts on both gears through g.
            let stretch = m.deflection(q) - self.transmission_error(index, t, q) + offset;
            let extra = stretch * m.stiffness_slope(t, q) * self.fault_factor(index, t, q);
            if extra != 0.0 {
                for (i, gi) in g.iter().enumerate() {
                    k[(i, m.pinion.index())] += gi * extra;
                }
            }
            // ... and -k de/dq from the errors moving with the gears' angles.
            if let Some(e) = &self.errors {
                let (p, w) = (m.pinion.index(), m.gear.index());
                let [dp, dg] = e.meshes[index].slopes(t, q[p], q[w]);
                for (i, gi) in g.iter().enumerate() {
                    k[(i, p)] -= gi * km * dp;
                    k[(i, w)] -= gi * km * dg;
                }
            }
        }
        let mut a = self.state_matrix_with(&k, &c);
        let [dd, dl] = self.torque_slopes(t, x[2 * N_DOF - 1]);
        a[(N_DOF, N_DOF)] += dd * self.inv_inertia[0];
        a[(2 * N_DOF - 1, 2 * N_DOF - 1)] -= dl * self.inv_inertia[N_DOF - 1];
        if self.driver_model == DriverModel::PrescribedSpeed {
            for j in 0..N_STATE {
                a[(0, j)] = 0.0;
                a[(N_DOF, j)] = 0.0;
            }
        }
        a
    }

    /// The state derivative, written term by term as the seed's equations (5)-(10). The chain
    /// topology is fixed (shafts D-P1, G1-P2, G2-L; meshes P1-G1, P2-G2), so indices are
    /// literal: this is the innermost function of every run. With backlash each mesh's force
    /// follows the contact its own stretch gives ([`Self::contact_at`]).
    #[inline(always)]
    pub fn derivative(&self, t: f64, x: &State) -> State {
        if self.has_backlash {
            self.derivative_in(t, x, self.contact_at(t, x))
        } else if self.form == RhsForm::Seed {
            // Time-phased meshes and constant torques: no policy checks on the hot path.
            let k = [self.meshes[0].stiffness(t), self.meshes[1].stiffness(t)];
            self.derivative_with(x, k, (self.driver_torque, self.load_torque), [0.0; 2])
        } else if self.form == RhsForm::Timed {
            // The same with torque histories: the general path's arithmetic less its no-ops
            // (a fault factor of 1, zero errors, a torque driver and load), so its bits.
            let k = [self.meshes[0].stiffness(t), self.meshes[1].stiffness(t)];
            self.derivative_with(x, k, self.torques_at(t), [0.0; 2])
        } else {
            let q = &x.as_slice()[..N_DOF];
            let k = [self.mesh_stiffness(0, t, q), self.mesh_stiffness(1, t, q)];
            let e = [
                self.transmission_error(0, t, q),
                self.transmission_error(1, t, q),
            ];
            let torques = self.torques(t, x[N_DOF], x[2 * N_DOF - 1]);
            self.hold_prescribed_driver(self.derivative_with(x, k, torques, e))
        }
    }

    /// The seed form's two mesh stiffnesses at `t` (time-phased meshes), N/m: shared by every
    /// column of a one-period solve, so computed once per stage.
    #[inline(always)]
    pub(crate) fn time_phased_stiffnesses(&self, t: f64) -> [f64; 2] {
        debug_assert!(self.form != RhsForm::General, "time-phased meshes only");
        [self.meshes[0].stiffness(t), self.meshes[1].stiffness(t)]
    }

    /// The constant torques (driver, load) of the seed form, N m.
    pub(crate) fn constant_torques(&self) -> (f64, f64) {
        (self.driver_torque, self.load_torque)
    }

    /// A prescribed-speed driver keeps its nominal speed: no deviation ever builds up.
    #[inline(always)]
    pub(super) fn hold_prescribed_driver(&self, mut d: State) -> State {
        if self.driver_model == DriverModel::PrescribedSpeed {
            d[0] = 0.0;
            d[N_DOF] = 0.0;
        }
        d
    }

    /// Equations (5)-(10) for given mesh stiffnesses, external torques and transmission
    /// errors, both meshes in contact (the linear mesh).
    #[inline(always)]
    fn derivative_with(&self, x: &State, k: [f64; 2], torques: (f64, f64), e: [f64; 2]) -> State {
        let w = self.chain_mesh_forces(&x.data.0[0], k, e);
        self.derivative_from_forces(x, w, torques)
    }

    /// Equations (5)-(10) for given tooth forces W_1, W_2 (N) and external torques (N m).
    #[inline(always)]
    pub(crate) fn derivative_from_forces(
        &self,
        x: &State,
        w: [f64; 2],
        torques: (f64, f64),
    ) -> State {
        State::from(self.chain_derivative(&x.data.0[0], w, torques))
    }
}

/// The right-hand side a gearbox's model choices allow (backlash aside, which has its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum RhsForm {
    /// The seed's: time-phased meshes, constant torques, no gear errors, a torque driver and
    /// load. The system is then time-periodic.
    Seed,
    /// The seed's with torque histories: time-phased meshes, no gear errors, a torque driver
    /// and load.
    Timed,
    /// Anything else: every policy evaluated (`Gearbox::mesh_stiffness`,
    /// `transmission_error`, `torques`, `hold_prescribed_driver`).
    #[default]
    General,
}

impl RhsForm {
    fn of(p: &GearboxParams, no_errors: bool) -> RhsForm {
        let timed = p.models.mesh_phase == MeshPhase::Time
            && no_errors
            && p.models.driver == DriverModel::Torque
            && p.models.load == LoadModel::Torque;
        match timed {
            true if p.loading.driver.is_constant() && p.loading.load.is_constant() => RhsForm::Seed,
            true => RhsForm::Timed,
            false => RhsForm::General,
        }
    }
}

/// Greatest common divisor.
pub fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl crate::solver::OdeSystem<N_STATE> for Gearbox {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &State) -> State {
        self.derivative(t, y)
    }

    fn jacobian(&self, t: f64, y: &State) -> StateMatrix {
        self.jacobian_at(t, y)
    }
}
