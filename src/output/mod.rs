//! Run outputs: recording during the run, spectra and statistics, the run folder (CSV, JSON,
//! TOML, PNG).

pub mod compare;
pub mod error;
pub mod excitation;
pub mod mesh_plot;
pub mod plot;
pub mod receptance;
pub mod recorder;
pub mod run_files;
pub mod run_folder;
pub mod spectrum;
pub mod summary;
pub mod vtk;

pub use error::OutputError;

/// `<label>_<stem>` or just `<stem>` for an unlabelled (single) wheel: the per-wheel column
/// names of `timeseries.csv` and `spectrum.csv`.
pub fn column(label: &str, stem: &str) -> String {
    if label.is_empty() {
        stem.to_string()
    } else {
        format!("{label}_{stem}")
    }
}
