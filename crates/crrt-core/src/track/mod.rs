//! Follow-the-leader tracking (SPEC §6). In progress.
