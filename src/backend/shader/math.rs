//! WGSL's scalar builtins (placeholder until the deterministic implementations land).
