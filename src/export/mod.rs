//! Stage `export`: see ARCHITECTURE.md. (Being built.)
