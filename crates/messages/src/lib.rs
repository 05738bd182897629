//! horizon-messages
