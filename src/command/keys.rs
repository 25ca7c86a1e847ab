//! `gearsweep keys`: every parameter key with its unit, allowed range, the seed preset's value
//! and its meaning, as one list every frontend prints or returns.

use serde::Serialize;

use crate::model::{ParamKey, Preset};

/// One parameter key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyInfo {
    /// The key as a study or `--set` spells it (`shaft1.stiffness`).
    pub name: String,
    /// Its unit (`N m/rad`; `1` for a ratio).
    pub unit: &'static str,
    /// The seed preset's value; `None` for an alias that sets several keys.
    pub seed: Option<f64>,
    /// The allowed range [min, max], in the key's unit.
    pub range: [f64; 2],
    pub description: String,
}

/// Every key, in declaration order.
pub fn keys() -> Vec<KeyInfo> {
    let seed = Preset::Seed.params();
    ParamKey::all()
        .iter()
        .map(|k| {
            let (lo, hi) = k.range();
            KeyInfo {
                name: k.name(),
                unit: k.unit(),
                seed: k.get(&seed),
                range: [lo, hi],
                description: k.description().to_string(),
            }
        })
        .collect()
}

/// The keys as the table `gearsweep keys` prints.
pub fn table(keys: &[KeyInfo]) -> String {
    let mut out = format!("{:<32} {:>12}  {:<10} meaning\n", "key", "seed", "unit");
    for k in keys {
        let value = k.seed.map_or_else(|| "-".to_string(), |v| format!("{v}"));
        out += &format!(
            "{:<32} {:>12}  {:<10} {}\n",
            k.name, value, k.unit, k.description
        );
    }
    out
}
