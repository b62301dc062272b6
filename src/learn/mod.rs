//! Stage `learn`: see ARCHITECTURE.md. (Being built.)
pub mod conditions;
