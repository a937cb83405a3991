//! Evaluations and benchmarks that print the figures the issues ask for.

pub mod bench;
pub mod corners;
pub mod edges;
pub mod hand;
pub mod seams;
pub mod teach;
