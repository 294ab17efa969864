//! Orbital mechanics: pure functions on nalgebra types, no state.

pub mod constants;
pub mod epoch;
pub mod gravity;
pub mod hill_frame;
pub mod igrf;
pub mod kepler;
pub mod lorentz;
pub mod magnetic_field;
pub mod mean_elements;
