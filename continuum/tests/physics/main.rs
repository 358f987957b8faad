mod bagnold;
#[path = "../common/mod.rs"]
mod common;
mod failures;
mod front_jump;
mod multigrid;
mod rest;
mod two_fluid;
