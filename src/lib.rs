//! Coupler and draft gear of a railway vehicle (Xu et al. 2012) as an FMI 2.0 co-simulation FMU.
//!
//! `physics` is the pure core; `fmi2` is the thin C-API layer above it (the only unsafe code).

pub mod fmi2;
#[deny(unsafe_code)]
pub mod physics;
