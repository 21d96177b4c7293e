//! Texture storage, formats and sampling (placeholder).
