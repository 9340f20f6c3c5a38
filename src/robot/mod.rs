//! TODO-OWNER: robot phase (see ARCHITECTURE.md).
