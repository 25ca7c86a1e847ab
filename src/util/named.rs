//! Enums chosen by name: a model policy, a solver method, a spectra policy. One declaration
//! ([`named_enum!`]) gives each value its name and doc line, and from them the parser with
//! typed errors and spelling suggestions, `Display`, serde, the command line's possible
//! values with their help, and the default (the first value).

use thiserror::Error;

use super::spelling::{did_you_mean, nearest};

/// An enum whose values are chosen by name.
pub trait Named: Copy + Eq + std::fmt::Debug + Send + Sync + 'static {
    /// What a value is, for messages (`mesh shape`).
    const WHAT: &'static str;
    /// Every value, the default first.
    const ALL: &'static [Self];

    /// The value's name in files, flags and dataset columns (`contact_length`).
    fn name(self) -> &'static str;

    /// One line on what the value means.
    fn doc(self) -> &'static str;

    /// Every value's name, in declaration order.
    fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|v| v.name()).collect()
    }

    /// The value called `text` (surrounding blanks ignored).
    fn parse_name(text: &str) -> Result<Self, UnknownName> {
        let wanted = text.trim();
        Self::ALL
            .iter()
            .copied()
            .find(|v| v.name() == wanted)
            .ok_or_else(|| UnknownName::new(Self::WHAT, wanted, &Self::names()))
    }
}

/// A name that is none of the values it should be.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown {what} '{name}'{}; valid: {}", did_you_mean(suggestion.as_deref()), valid.join(", "))]
pub struct UnknownName {
    /// What was asked for (`mesh shape`).
    pub what: &'static str,
    pub name: String,
    /// The nearest valid name, when the given one looks like a typo of it.
    pub suggestion: Option<String>,
    pub valid: Vec<String>,
}

impl UnknownName {
    pub fn new<S: AsRef<str>>(what: &'static str, name: &str, valid: &[S]) -> UnknownName {
        UnknownName {
            what,
            name: name.to_string(),
            suggestion: nearest(name, valid).map(str::to_string),
            valid: valid.iter().map(|v| v.as_ref().to_string()).collect(),
        }
    }
}

/// Declares an enum chosen by name: `name = "text"` per value, doc comments as its help,
/// the first value the default.
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($what:literal) {
            $( $(#[doc = $doc:literal])* $variant:ident = $text:expr ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        $vis enum $name {
            $( $(#[doc = $doc])* $variant ),+
        }

        impl $crate::util::named::Named for $name {
            const WHAT: &'static str = $what;
            const ALL: &'static [Self] = &[$($name::$variant),+];

            fn name(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }

            fn doc(self) -> &'static str {
                match self { $($name::$variant => concat!($($doc),*).trim_ascii()),+ }
            }
        }

        impl $name {
            /// Every value, the default first.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The value's name in files, flags and columns.
            pub fn name(self) -> &'static str {
                <$name as $crate::util::named::Named>::name(self)
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::ALL[0]
            }
        }

        impl std::str::FromStr for $name {
            type Err = $crate::util::named::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                <$name as $crate::util::named::Named>::parse_name(s)
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let text = String::deserialize(d)?;
                text.parse().map_err(serde::de::Error::custom)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Named;

    crate::named_enum! {
        /// A test enum.
        enum Colour ("colour") {
            /// The default.
            Red = "red",
            /// Another.
            DarkBlue = "dark_blue",
        }
    }

    #[test]
    fn names_parse_and_suggest() {
        assert_eq!(Colour::default(), Colour::Red);
        assert_eq!("dark_blue".parse::<Colour>(), Ok(Colour::DarkBlue));
        assert_eq!(Colour::DarkBlue.doc(), "Another.");
        let e = "dark_blu".parse::<Colour>().unwrap_err();
        assert_eq!(e.suggestion.as_deref(), Some("dark_blue"));
        assert_eq!(
            e.to_string(),
            "unknown colour 'dark_blu' (did you mean 'dark_blue'?); valid: red, dark_blue"
        );
        assert_eq!(
            serde_json::to_string(&Colour::DarkBlue).unwrap(),
            "\"dark_blue\""
        );
    }
}
