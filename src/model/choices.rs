//! The model policies: which stiffness shape, stiffness source, mesh phasing, driver and load
//! a gearbox has. Each policy is declared once, in [`model_policies!`] below, with its value
//! type, its dataset column and its place in the variant id; everything else derives from
//! that: the [`Models`] struct, [`ModelChoice`] (one value of one policy, as a study's model
//! axis varies it), the names and typed parse errors, the command-line flags, the study's
//! `[base]` fields and the dataset columns. A new policy is its value enum (a
//! [`crate::named_enum!`]) plus one line here.

use super::iso6336::MeshStiffnessSource;
use super::loads::{DriverModel, LoadModel, MeshPhase};
use super::mesh_shape::MeshShape;
use crate::util::named::{Named, UnknownName};

macro_rules! model_policies {
    (
        $(
            $(#[doc = $doc:literal])*
            $variant:ident: $field:ident: $ty:ty, column $column:literal, id_rank $rank:literal;
        )+
    ) => {
        crate::named_enum! {
            /// A model policy, by the name used in `[base]`, on model axes and as a flag.
            pub enum Policy ("model policy") {
                $( $(#[doc = $doc])* $variant = stringify!($field) ),+
            }
        }

        impl Policy {
            /// Its dataset column (the value's name in every row).
            pub fn column(self) -> &'static str {
                match self { $(Policy::$variant => $column),+ }
            }

            /// Position in the variant id's hash. Frozen: ids written before a policy was
            /// added or reordered must stay valid.
            fn id_rank(self) -> u8 {
                match self { $(Policy::$variant => $rank),+ }
            }

            /// Names of the policy's values, the default first.
            pub fn value_names(self) -> Vec<&'static str> {
                match self { $(Policy::$variant => <$ty as Named>::names()),+ }
            }

            /// Doc lines of the policy's values, in the order of [`Self::value_names`].
            pub fn value_docs(self) -> Vec<&'static str> {
                match self {
                    $(Policy::$variant => <$ty as Named>::ALL.iter().map(|v| v.doc()).collect()),+
                }
            }

            /// The value of this policy called `text`.
            pub fn parse_value(self, text: &str) -> Result<ModelChoice, UnknownName> {
                match self {
                    $(Policy::$variant => <$ty as Named>::parse_name(text).map(ModelChoice::$variant)),+
                }
            }
        }

        /// One value of one model policy.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ModelChoice {
            $($variant($ty)),+
        }

        impl serde::Serialize for ModelChoice {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                use serde::ser::SerializeStruct;
                let mut m = s.serialize_struct("ModelChoice", 2)?;
                m.serialize_field("policy", self.policy().name())?;
                m.serialize_field("value", self.value())?;
                m.end()
            }
        }

        impl ModelChoice {
            pub fn policy(self) -> Policy {
                match self { $(ModelChoice::$variant(_) => Policy::$variant),+ }
            }

            /// The value's name, e.g. `contact_length`.
            pub fn value(self) -> &'static str {
                match self { $(ModelChoice::$variant(v) => v.name()),+ }
            }
        }

        /// Every model policy of a gearbox; the default of each is the seed's.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize)]
        pub struct Models {
            $( $(#[doc = $doc])* pub $field: $ty, )+
        }

        impl Models {
            /// The value of `policy`.
            pub fn get(&self, policy: Policy) -> ModelChoice {
                match policy { $(Policy::$variant => ModelChoice::$variant(self.$field)),+ }
            }

            /// Sets one policy.
            pub fn set(&mut self, choice: ModelChoice) {
                match choice { $(ModelChoice::$variant(v) => self.$field = v),+ }
            }
        }
    };
}

model_policies! {
    /// How the mesh stiffness is phased: by time (seed eq. 3) or by the pinion's rotation.
    MeshPhase: mesh_phase: MeshPhase, column "mesh_phase", id_rank 0;
    /// What drives the input shaft.
    Driver: driver: DriverModel, column "driver_model", id_rank 3;
    /// What the output shaft drives.
    Load: load: LoadModel, column "load_model", id_rank 4;
    /// Shape of the mesh stiffness over a mesh cycle.
    MeshShape: mesh_shape: MeshShape, column "mesh_shape", id_rank 1;
    /// Where the mean mesh stiffness km comes from.
    MeshStiffness: mesh_stiffness: MeshStiffnessSource, column "mesh_stiffness", id_rank 2;
}

impl Models {
    /// Every policy's value, in declaration (column) order.
    pub fn choices(&self) -> Vec<ModelChoice> {
        Policy::ALL.iter().map(|p| self.get(*p)).collect()
    }

    /// The policies that differ from the default, in variant-id order, as `policy=value`
    /// (what a variant id hashes, so a default model leaves the id unchanged).
    pub(crate) fn id_tags(&self) -> Vec<String> {
        let mut policies: Vec<Policy> = Policy::ALL
            .iter()
            .copied()
            .filter(|p| self.get(*p) != Models::default().get(*p))
            .collect();
        policies.sort_by_key(|p| p.id_rank());
        policies
            .into_iter()
            .map(|p| format!("{}={}", p.name(), self.get(p).value()))
            .collect()
    }

    /// True when `choice` is this gearbox's value of its policy.
    pub fn has(&self, choice: ModelChoice) -> bool {
        self.get(choice.policy()) == choice
    }
}

/// Every combination of the given choices applied to `base` (just `base` with none): the
/// models a study's variants can have, for checking that a key is used by some.
pub(crate) fn model_combinations(base: Models, axes: &[&[ModelChoice]]) -> Vec<Models> {
    let mut out = vec![base];
    for choices in axes {
        out = out
            .iter()
            .flat_map(|m| {
                choices.iter().map(move |c| {
                    let mut m = *m;
                    m.set(*c);
                    m
                })
            })
            .collect();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policies_parse_their_values_and_tag_ids_in_the_frozen_order() {
        let c = Policy::MeshShape.parse_value("contact_length").unwrap();
        assert_eq!(c, ModelChoice::MeshShape(MeshShape::ContactLength));
        assert!(Policy::Driver.parse_value("fan").is_err());
        let mut m = Models::default();
        assert!(m.id_tags().is_empty());
        m.set(ModelChoice::Load(LoadModel::Fan));
        m.set(c);
        // Shape before load, whatever the declaration order.
        assert_eq!(m.id_tags(), ["mesh_shape=contact_length", "load=fan"]);
        assert_eq!(Policy::Load.column(), "load_model");
    }
}
