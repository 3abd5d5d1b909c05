//! Placeholder until the figure module lands (replaced by the plotters implementation).
use crate::record::Recording;
/// Error writing a figure.
#[derive(Debug)]
pub struct FigureError(pub String);
impl std::fmt::Display for FigureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for FigureError {}
/// Writes the figures.
pub fn write_figures(
    _rec: &Recording,
    _out: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, FigureError> {
    Ok(Vec::new())
}
