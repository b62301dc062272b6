//! Stage `gen`: see ARCHITECTURE.md. (Being built.)
