//! Errors of the relief functions.

/// Why a relief function refused its inputs or parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReliefError {
    /// The stroke set does not fit together.
    #[error(transparent)]
    Strokes(#[from] relievo_types::StrokeSetError),
    /// A parameter is out of range.
    #[error("parameter `{name}` {problem}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// An input image or relief does not match the stroke set.
    #[error("{0}")]
    Input(String),
    /// The fast marching refused its inputs.
    #[error(transparent)]
    Fmm(#[from] crate::fmm::FmmError),
    /// A cues file or cue that cannot be used (file, line and which cue).
    #[error("{0}")]
    Cues(String),
    /// The sparse solver failed.
    #[error("sparse Cholesky failed: {0}")]
    Solver(String),
}

impl ReliefError {
    pub(crate) fn param(name: &'static str, problem: impl Into<String>) -> Self {
        ReliefError::Param {
            name,
            problem: problem.into(),
        }
    }
}
