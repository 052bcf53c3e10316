//! Closed-form and independent reference solutions used by the tests and the docs.

pub mod discrete_support;
pub mod timoshenko_span;
