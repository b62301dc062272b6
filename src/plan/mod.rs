//! Stage `plan`: see ARCHITECTURE.md. (Being built.)
