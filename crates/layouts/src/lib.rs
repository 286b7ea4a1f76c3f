//! Placeholder; filled in by the layouts work.
