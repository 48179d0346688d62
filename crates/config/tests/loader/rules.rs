//! Validation rules, one test each, asserting what a user sees: the line, the id named, the
//! label under the value.
