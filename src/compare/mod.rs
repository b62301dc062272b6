//! Stage `compare`: see ARCHITECTURE.md. (Being built.)
