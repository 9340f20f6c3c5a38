//! TODO-OWNER: syntax phase (see ARCHITECTURE.md).
