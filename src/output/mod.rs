//! Run outputs: recording during the run, spectra and statistics, the run folder (CSV, JSON,
//! TOML, PNG).

pub mod compare;
pub mod mesh_plot;
pub mod plot;
pub mod recorder;
pub mod run_folder;
pub mod spectrum;
pub mod summary;
