//! Validation of a session request, one file per part: the [`task`] it
//! becomes, the robot's model and the state space it defines ([`robot`],
//! [`states`]), the human models over it ([`humans`]), the grid form
//! ([`grid`]), transition lists and their outcomes ([`transitions`]) and the
//! options ([`options`]).

mod grid;
mod humans;
pub mod options;
mod robot;
pub mod states;
pub mod task;
mod transitions;
