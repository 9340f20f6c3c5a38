//! TODO-OWNER: grasp phase (see ARCHITECTURE.md).
