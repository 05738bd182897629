//! horizon-rt
