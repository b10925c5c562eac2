//! Rendering shared by the report and the diagnosis: one document model
//! written as HTML and Markdown (`doc`), and the SVG plots of sweeps
//! (`plot`, plotters).

pub mod doc;
pub mod plot;
