//! Stage `check`: see ARCHITECTURE.md. (Being built.)
