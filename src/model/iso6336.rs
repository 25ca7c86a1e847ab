//! Mean mesh stiffness from ISO 6336-1 (method B): the single stiffness c' and the mesh
//! stiffness c_gamma_alpha of a stage, from its geometry and load.
//!
//! c'_th = 1 / q' with q' = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 +
//! C7 x2/z_n2 + C8 x1^2 + C9 x2^2 (mm um / N); c' = c'_th C_M C_R C_B cos beta, times
//! ((F_t K_A / b) / 100)^0.25 below 100 N/mm; c_gamma_alpha = c' (0.75 eps_alpha + 0.25),
//! times 0.9 below eps_alpha = 1.2; c_gamma_beta = 0.85 c_gamma_alpha. Assumed here: solid
//! gear blanks (C_R = 1), a basic rack with dedendum h_fP = (h + 0.25) m_n (C_B), K_A = 1
//! (the torsional model carries the dynamic load itself).

use serde::Serialize;

use super::tooth_geometry::StageGeometry;

crate::named_enum! {
/// Where the mean mesh stiffness km of both meshes comes from.
pub enum MeshStiffnessSource ("mesh stiffness source") {
    /// `mesh1.stiffness` and `mesh2.stiffness` as given (the seed's 4.62e6 N/m; default).
    Given = "given",
    /// ISO 6336-1 method B from the tooth geometry, face width and load.
    Iso6336 = "iso6336",
}
}

/// The c'_th regression coefficients C1..C9 of ISO 6336-1, mm um / N.
pub const Q_COEFFICIENTS: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];
/// Theoretical correction factor C_M (measured against calculated stiffness).
pub const C_M: f64 = 0.8;
/// Gear blank factor C_R of solid gears.
pub const C_R_SOLID: f64 = 1.0;
/// Specific load below which c' is reduced, N/mm.
pub const REFERENCE_SPECIFIC_LOAD: f64 = 100.0;
/// Bottom clearance of the basic rack, in modules (h_fP = h_aP + this).
pub const RACK_CLEARANCE: f64 = 0.25;
/// The range of x1 + x2 the c'_th regression is stated for.
pub const PROFILE_SHIFT_SUM_RANGE: (f64, f64) = (-0.5, 2.0);

/// ISO 6336-1 stiffness of one stage, every factor kept so a user can check it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IsoStiffness {
    /// Virtual tooth counts z_n.
    pub virtual_teeth: [f64; 2],
    /// Theoretical single stiffness c'_th, N/(mm um).
    pub c_th: f64,
    /// Basic rack factor C_B.
    pub c_b: f64,
    /// Load factor ((F_t/b)/100)^0.25, or 1 at or above 100 N/mm.
    pub load_factor: f64,
    /// Specific load F_t / b, N/mm.
    pub specific_load: f64,
    /// Single stiffness c', N/(mm um).
    pub single: f64,
    /// Mesh stiffness c_gamma_alpha, N/(mm um).
    pub mesh_alpha: f64,
    /// Mesh stiffness c_gamma_beta, N/(mm um).
    pub mesh_beta: f64,
    /// Profile contact ratio used.
    pub profile_ratio: f64,
    /// The model's mean mesh stiffness km = c_gamma_alpha b cos^2 a_t, N/m: the seed refers
    /// the mesh to the pitch radius (W = k (R_p theta_p - R_g theta_g)), and a stiffness along
    /// the line of action acts on the base radius R cos a_t, so it enters as k cos^2 a_t.
    pub km: f64,
}

/// Why ISO 6336-1 cannot give a stiffness for a stage.
#[derive(Debug, Clone, PartialEq)]
pub enum IsoStiffnessError {
    NoFaceWidth,
    ProfileShiftOutOfRange(f64),
}

/// ISO 6336-1 mesh stiffness of `stage` carrying tangential force `tangential_force` (N) at
/// the reference circle.
pub fn iso_stiffness(
    stage: &StageGeometry,
    tangential_force: f64,
) -> Result<IsoStiffness, IsoStiffnessError> {
    if stage.face_width <= 0.0 {
        return Err(IsoStiffnessError::NoFaceWidth);
    }
    let [x1, x2] = stage.profile_shift;
    let (lo, hi) = PROFILE_SHIFT_SUM_RANGE;
    if !(lo..=hi).contains(&(x1 + x2)) {
        return Err(IsoStiffnessError::ProfileShiftOutOfRange(x1 + x2));
    }
    let [zn1, zn2] = stage.virtual_teeth();
    let c = Q_COEFFICIENTS;
    let q = c[0]
        + c[1] / zn1
        + c[2] / zn2
        + c[3] * x1
        + c[4] * x1 / zn1
        + c[5] * x2
        + c[6] * x2 / zn2
        + c[7] * x1 * x1
        + c[8] * x2 * x2;
    let c_th = 1.0 / q;
    let dedendum = stage.addendum + RACK_CLEARANCE;
    let alpha_n_deg = stage.normal_pressure_angle().to_degrees();
    let c_b = (1.0 + 0.5 * (1.2 - dedendum)) * (1.0 - 0.02 * (20.0 - alpha_n_deg));
    let face_mm = stage.face_width * 1e3;
    let specific_load = tangential_force / face_mm;
    let load_factor = if specific_load >= REFERENCE_SPECIFIC_LOAD {
        1.0
    } else {
        (specific_load / REFERENCE_SPECIFIC_LOAD).powf(0.25)
    };
    let single = c_th * C_M * C_R_SOLID * c_b * stage.helix_angle.cos() * load_factor;
    let profile_ratio = stage.contact().profile_ratio;
    let mut mesh_alpha = single * (0.75 * profile_ratio + 0.25);
    if profile_ratio < 1.2 {
        mesh_alpha *= 0.9;
    }
    // N/(mm um) * mm = N/um = 1e6 N/m.
    let cos_at = stage.pressure_angle.cos();
    let km = mesh_alpha * face_mm * 1e6 * cos_at * cos_at;
    Ok(IsoStiffness {
        virtual_teeth: [zn1, zn2],
        c_th,
        c_b,
        load_factor,
        specific_load,
        single,
        mesh_alpha,
        mesh_beta: 0.85 * mesh_alpha,
        profile_ratio,
        km,
    })
}
