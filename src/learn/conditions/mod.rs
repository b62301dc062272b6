//! Condition learners (being built).
