//! TODO-OWNER: plan phase (see ARCHITECTURE.md).
