mod cfd_hydrostatic;
mod cfd_packed_bed;
mod cfd_solver_error;
mod cfd_suspensions;
#[path = "../common/mod.rs"]
mod common;
mod conservation;
#[path = "../coupling_common/mod.rs"]
mod coupling_common;
mod coupling_contact;
mod coupling_determinism;
mod coupling_forces;
mod coupling_settling;
mod coupling_stability;
mod heat;
mod hertz_impact;
mod nan_guard;
mod nscd;
mod packings;
mod rolling;
mod shear;
