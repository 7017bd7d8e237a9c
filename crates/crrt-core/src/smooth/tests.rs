//! Tests of the whole smoother on planned paths.
