//! horizon-nlp: the sparse NLP solver.
pub mod problem;
pub use problem::NlpProblem;
