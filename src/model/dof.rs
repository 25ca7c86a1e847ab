//! The degrees of freedom of the six-DOF model and the gears that carry teeth.

/// A degree of freedom of the six-DOF model (seed Fig. 3), in state-vector order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    Driver = 0,
    Pinion1 = 1,
    Gear1 = 2,
    Pinion2 = 3,
    Gear2 = 4,
    Load = 5,
}

impl Dof {
    pub const ALL: [Dof; 6] = [
        Dof::Driver,
        Dof::Pinion1,
        Dof::Gear1,
        Dof::Pinion2,
        Dof::Gear2,
        Dof::Load,
    ];

    /// Name used in keys and outputs (`driver`, `pinion1`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Dof::Driver => "driver",
            Dof::Pinion1 => "pinion1",
            Dof::Gear1 => "gear1",
            Dof::Pinion2 => "pinion2",
            Dof::Gear2 => "gear2",
            Dof::Load => "load",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// One gear whose tooth count is a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ToothedGear {
    Pinion1,
    Gear1,
    Pinion2,
    Gear2,
}

impl ToothedGear {
    pub const ALL: [ToothedGear; 4] = [
        ToothedGear::Pinion1,
        ToothedGear::Gear1,
        ToothedGear::Pinion2,
        ToothedGear::Gear2,
    ];

    /// Name used in keys (`pinion1`, `gear1`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ToothedGear::Pinion1 => "pinion1",
            ToothedGear::Gear1 => "gear1",
            ToothedGear::Pinion2 => "pinion2",
            ToothedGear::Gear2 => "gear2",
        }
    }
}
