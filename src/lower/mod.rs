//! Stage `lower`: see ARCHITECTURE.md. (Being built.)
