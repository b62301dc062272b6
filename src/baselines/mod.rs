//! Stage `baselines`: see ARCHITECTURE.md. (Being built.)
