//! Control: reference trajectories, linear models, the hybrid Riccati solver and control laws.

pub mod reference;
