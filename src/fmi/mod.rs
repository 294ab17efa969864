//! The FMI layer: a version-neutral [`model::Model`] trait with its variable table, the
//! modelDescription writer, and the FMI 2.0 co-simulation C ABI over any model.

pub mod bytes;
pub mod fmi2;
pub mod model;
pub mod model_description;
pub mod slave;
