//! horizon-ocp
