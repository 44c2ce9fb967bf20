//! The control layer, one module per concept (like PX4's control
//! libraries): the ISA PID, the mixer between virtual inputs and
//! actuators, the allocation of angular-acceleration demands onto the
//! rotors, the quaternion attitude loops, reference shaping, the
//! pole-placement design helpers, the rotor-borne hold of the
//! transitions, and the [`Estimate`] every controller reads. The flight controllers (`vtol`, `fixed_wing`,
//! `transition`, `back_transition`) are built from these.

pub(crate) mod allocator;
pub mod attitude;
pub mod design;
pub mod estimate;
pub mod margins;
pub(crate) mod mixer;
pub mod pid;
pub(crate) mod rotor_hold;
pub mod shaping;

pub use allocator::{Allocation, Allocator};
pub use attitude::{AttitudeLoops, AttitudePids};
pub use estimate::Estimate;
pub(crate) use mixer::unmix;
pub use mixer::{mix, Virtual};
pub use pid::{Pid, PidGains};
pub(crate) use rotor_hold::{lag_limited_omega, RotorHold};
