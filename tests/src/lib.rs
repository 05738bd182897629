//! horizon-tests
