//! horizon-cli
