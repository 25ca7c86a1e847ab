//! The gearbox with backlash as the nonlinear system it is: its periodic orbits by shooting
//! from several starts, with stability and contact pattern ([`orbits`]), every attractor at a
//! speed including period-n orbits and motion that is not periodic ([`attractors`]), and its speed
//! response, continued in speed through folds and swept up and down in time ([`response`]).

mod attractors;
mod branches;
mod orbits;
mod ramp;
mod response;

pub use attractors::{
    attractors, AttractorOptions, Attractors, NonPeriodicMotion, DEFAULT_MAX_PERIOD,
};
pub use branches::{BranchOrigin, BranchSource, MAX_BRANCHES};
pub use orbits::{
    contact_orbits, sample_orbit, ContactOrbit, OrbitStart, PeriodicOrbits, StartAttempt,
    VARIATIONAL,
};
pub use ramp::{SpeedSweep, SweepDirection, SweepPoint};
pub use response::{
    speed_response, ResponseBranch, ResponseError, ResponseOptions, ResponsePoint, SpeedResponse,
    MAX_SEARCH_POINTS, RESPONSE_POINTS,
};
