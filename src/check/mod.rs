//! The checker: resolves names, checks types, units, arity and rigidity, and
//! produces the typed, span-free [`hir::Program`].

pub mod hir;
