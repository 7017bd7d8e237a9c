//! crrt CLI library.
