//! Stage `format`: see ARCHITECTURE.md. (Being built.)
