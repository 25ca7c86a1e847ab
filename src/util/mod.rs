//! The bottom layer: what every other module may use and nothing here uses them. Hashing
//! and random-access sampling, the user's request to stop, spelling suggestions, and the one
//! mechanism by which an enum is chosen by name in files and on the command line.

pub mod error_kind;
pub mod hash;
pub mod interrupt;
pub mod json_float;
pub mod named;
pub mod option_style;
pub mod sampling;
pub mod shown;
pub mod spelling;
