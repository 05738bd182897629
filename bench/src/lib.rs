//! horizon-bench
