//! Physics in rapier: building worlds from scenes and stepping them.
