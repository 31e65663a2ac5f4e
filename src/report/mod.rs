//! `nsbsim report` and `nsbsim compare`: figures and an HTML page from logs alone.

pub mod figures;
