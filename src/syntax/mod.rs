//! Stage `syntax`: see ARCHITECTURE.md. (Being built.)
pub mod ast;
