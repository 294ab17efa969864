//! Control: reference trajectories, the linear models, the hybrid Riccati solver, the two
//! formulations' laws (paper 2's Cartesian hybrid LQR, paper 1's mean-element laws) behind one
//! [`law::ControlLaw`] trait, the impulse schedule and the hybrid cost. No FMI names here.

pub mod asymptotic_lqr;
pub mod care;
pub mod cost;
pub mod design;
pub mod hybrid_lqr;
pub mod law;
pub mod linear_model;
pub mod mean_element_law;
pub mod mean_element_model;
pub mod reference;
pub mod riccati;
pub mod schedule;
