//! TODO-OWNER: ir phase (see ARCHITECTURE.md).
