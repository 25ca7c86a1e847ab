//! The signals a run can record and analyse.

use std::fmt;
use std::str::FromStr;

use serde::{Serialize, Serializer};

use super::error::SettingsError;
use crate::model::{Dof, DofVector, Gearbox, State, N_DOF};
use crate::util::spelling::nearest;

/// A recorded signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Absolute speed of a DOF, rad/s (`speed.load` is the seed's signal).
    Speed(Dof),
    /// Dynamic mesh force W_i = k_i(t) delta_i of mesh 1 or 2, N (`mesh1.force`).
    MeshForce(usize),
}

impl Signal {
    pub fn all() -> Vec<Signal> {
        let mut v: Vec<Signal> = Dof::ALL.into_iter().map(Signal::Speed).collect();
        v.push(Signal::MeshForce(1));
        v.push(Signal::MeshForce(2));
        v
    }

    pub fn name(self) -> String {
        match self {
            Signal::Speed(d) => format!("speed.{}", d.name()),
            Signal::MeshForce(i) => format!("mesh{i}.force"),
        }
    }

    /// Unit of the signal's values.
    pub fn unit(self) -> &'static str {
        match self {
            Signal::Speed(_) => "rad/s",
            Signal::MeshForce(_) => "N",
        }
    }

    /// Human-readable description for plot axes.
    pub fn description(self) -> String {
        match self {
            Signal::Speed(d) => format!("{} speed", d.name()),
            Signal::MeshForce(i) => format!("mesh {i} force"),
        }
    }
}

impl FromStr for Signal {
    type Err = SettingsError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim();
        let all = Signal::all();
        if let Some(sig) = all.iter().find(|sig| sig.name() == wanted) {
            return Ok(*sig);
        }
        let names: Vec<String> = all.iter().map(|s| s.name()).collect();
        Err(SettingsError::UnknownSignal {
            name: wanted.to_string(),
            suggestion: nearest(wanted, &names).map(str::to_string),
            valid: names.join(", "),
        })
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for Signal {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// Reads a signal's value from the state, given the nominal speeds.
#[derive(Debug, Clone, Copy)]
pub struct SignalProbe {
    signal: Signal,
    nominal_speeds: DofVector,
}

impl SignalProbe {
    pub fn new(signal: Signal, gearbox: &Gearbox) -> SignalProbe {
        SignalProbe {
            signal,
            nominal_speeds: gearbox.nominal_speeds(),
        }
    }

    #[inline]
    pub fn value(&self, gearbox: &Gearbox, t: f64, x: &State) -> f64 {
        match self.signal {
            Signal::Speed(d) => self.nominal_speeds[d.index()] + x[N_DOF + d.index()],
            Signal::MeshForce(i) => gearbox.tooth_force(i - 1, t, x),
        }
    }
}
