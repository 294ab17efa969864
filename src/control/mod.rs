//! Control: reference trajectories, the linear model, the hybrid Riccati solver and the
//! Cartesian hybrid LQR (paper 2).

pub mod asymptotic_lqr;
pub mod care;
pub mod hybrid_lqr;
pub mod linear_model;
pub mod mean_element_model;
pub mod reference;
pub mod riccati;
