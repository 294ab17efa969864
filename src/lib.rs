//! Lorentz-augmented spacecraft formation flight: orbital mechanics, the formation plant, the
//! hybrid LQR controller, and the FMI layer that exports them as co-simulation FMUs.
//!
//! Physics and control (`astro`, `plant`, `control`) know nothing of FMI; `fmi` knows nothing of
//! physics; `models` is the glue that turns each into an FMU model, and the line below exports
//! them.

pub mod analysis;
pub mod astro;
pub mod control;
pub mod fmi;
pub mod models;
pub mod plant;

export_models!(models::plant::PlantModel, models::controller::ControllerModel);
