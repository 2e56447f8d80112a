//! What can go wrong in a sensitivity analysis: a leaf, which every module returns and which
//! imports none of them.

/// What can go wrong in a sensitivity analysis.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    /// A factor is malformed.
    #[error("factor `{factor}`: {reason}")]
    Factor {
        /// The factor.
        factor: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A design cannot be built or does not fit its outputs.
    #[error("{0}")]
    Design(String),
    /// A sample file is malformed.
    #[error("{file}:{line}{}: {message}", column.map(|c| format!(":{c}")).unwrap_or_default())]
    SampleFile {
        /// The file.
        file: String,
        /// Its line (1-based).
        line: usize,
        /// The column (1-based), where one value is at fault.
        column: Option<usize>,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("{path}: {message}")]
    Figure {
        /// The figure file.
        path: String,
        /// What went wrong.
        message: String,
    },
}
