//! The FMU models: the plant and the controller as [`crate::fmi::model::Model`] implementations,
//! and the one list of exported models that the FMI layer instantiates from.

pub mod controller;
pub mod plant;

use crate::fmi::model::Model;
use crate::fmi::model_description::{documentation_html, fmi2_xml, guid};
use crate::fmi::slave::{ModelSlave, Slave};
use std::sync::OnceLock;

/// One exported model.
struct Entry {
    identifier: &'static str,
    guid: String,
    factory: fn() -> Box<dyn Slave>,
    files: fn() -> GeneratedFiles,
}

fn entry<M: Model>() -> Entry {
    Entry {
        identifier: M::IDENTIFIER,
        guid: guid::<M>(),
        factory: || Box::new(ModelSlave::<M>::new()),
        files: || GeneratedFiles {
            identifier: M::IDENTIFIER,
            fmi2_xml: fmi2_xml::<M>(),
            documentation: documentation_html::<M>(),
        },
    }
}

/// Every model this library exports.
fn registry() -> &'static [Entry] {
    static REG: OnceLock<Vec<Entry>> = OnceLock::new();
    REG.get_or_init(|| vec![entry::<plant::PlantModel>(), entry::<controller::ControllerModel>()])
}

/// A new instance of the model whose modelDescription has this GUID.
pub fn instantiate(guid: &str) -> Option<Box<dyn Slave>> {
    registry().iter().find(|e| e.guid == guid).map(|e| (e.factory)())
}

/// A new instance of the model with this modelIdentifier.
pub fn instantiate_like(identifier: &str) -> Option<Box<dyn Slave>> {
    registry().iter().find(|e| e.identifier == identifier).map(|e| (e.factory)())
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

/// The generated files of every exported model.
pub fn generated_files() -> Vec<GeneratedFiles> {
    registry().iter().map(|e| (e.files)()).collect()
}
