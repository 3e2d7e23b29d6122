//! Python bindings (module `fivebar._native`).
