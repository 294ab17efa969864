//! The FMU models: the plant and the controller as [`crate::fmi::model::Model`] implementations.

pub mod controller;
pub mod plant;

use crate::fmi::model::Model;
use crate::fmi::model_description::guid;
use crate::fmi::slave::{ModelSlave, Slave};
use std::sync::OnceLock;

type Factory = fn() -> Box<dyn Slave>;

fn factory<M: Model>() -> Box<dyn Slave> {
    Box::new(ModelSlave::<M>::new())
}

/// (modelIdentifier, GUID, factory) of every model this library exports.
fn registry() -> &'static [(&'static str, String, Factory)] {
    static REG: OnceLock<Vec<(&'static str, String, Factory)>> = OnceLock::new();
    REG.get_or_init(|| {
        vec![(plant::PlantModel::IDENTIFIER, guid::<plant::PlantModel>(), factory::<plant::PlantModel>)]
    })
}

/// A new instance of the model whose modelDescription has this GUID.
pub fn instantiate(guid: &str) -> Option<Box<dyn Slave>> {
    registry().iter().find(|(_, g, _)| g == guid).map(|(_, _, f)| f())
}

/// A new instance of the model with this modelIdentifier.
pub fn instantiate_like(identifier: &str) -> Option<Box<dyn Slave>> {
    registry().iter().find(|(id, _, _)| *id == identifier).map(|(_, _, f)| f())
}

/// Generated files of one model: its identifier, FMI 2.0 modelDescription.xml and documentation.
pub struct GeneratedFiles {
    /// modelIdentifier (the folder name under `modelDescription/`).
    pub identifier: &'static str,
    /// `fmi2/modelDescription.xml`.
    pub fmi2_xml: String,
    /// `documentation/index.html`.
    pub documentation: String,
}

fn files<M: Model>() -> GeneratedFiles {
    use crate::fmi::model_description::{documentation_html, fmi2_xml};
    GeneratedFiles {
        identifier: M::IDENTIFIER,
        fmi2_xml: fmi2_xml::<M>(),
        documentation: documentation_html::<M>(),
    }
}

/// The generated files of every exported model.
pub fn generated_files() -> Vec<GeneratedFiles> {
    vec![files::<plant::PlantModel>(), files::<controller::ControllerModel>()]
}
