//! Command-line parsing of named enums: the possible values, their help and the typed value
//! all come from the enum's [`Named`] declaration.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

use gearsweep::util::named::Named;

/// A clap value parser for `T`, listing every value with its doc line.
pub fn named<T: Named + Clone>() -> impl TypedValueParser<Value = T> {
    possible_values(T::ALL.iter().map(|v| (v.name(), v.doc())))
        .map(|text: String| T::parse_name(&text).expect("clap admits only possible values"))
}

/// A parser of `(name, help)` pairs as possible values.
pub fn possible_values(
    values: impl IntoIterator<Item = (&'static str, &'static str)>,
) -> PossibleValuesParser {
    PossibleValuesParser::new(
        values
            .into_iter()
            .map(|(name, help)| PossibleValue::new(name).help(help)),
    )
}
