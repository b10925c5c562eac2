//! rubberdem: a bonded-particle DEM engine for rubber-like specimens built
//! as regular sphere packings joined by contact bonds (Ren, Cheng & Xu, "A
//! DEM method for simulating rubber tyre"), with exact lattice theory to
//! verify it. Data flows one way through the modules:
//! specimen → law → theory → solver → experiment → io.

pub mod bench;
pub mod crosscheck;
pub mod diagnose;
pub mod error;
pub mod experiment;
pub mod io;
pub mod law;
pub mod machine;
pub mod peers;
pub mod physics;
pub mod progress;
pub mod render;
pub mod report;
pub mod specimen;
pub mod study;
pub mod summary;
pub mod sweep;
pub mod theory;
pub mod validate;
pub mod verdict;

pub use error::{Error, Result};
pub mod solver;
