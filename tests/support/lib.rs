//! Independent oracles for the integration tests (kept apart from crrt-core's own code).
