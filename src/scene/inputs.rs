//! What loading a scene shares across its tables: the inputs (budget, caches, files read) and the
//! range checks of numbers.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::limits::Budget;
use crate::render::mesh::Mesh;
use crate::texture::Texture2D;

/// What loading a scene's files shares: the memory budget, one parse per OBJ path, and the list of
/// files read (outputs are checked against it).
pub(super) struct Inputs<'a> {
    pub(super) path: &'a Path,
    pub(super) base: &'a Path,
    pub(super) budget: &'a mut Budget,
    pub(super) objs: HashMap<PathBuf, (Mesh, Option<Vec<glam::Vec2>>)>,
    /// One decoded texture per (file, format, mip levels), shared by the objects that use it.
    pub(super) textures: HashMap<(PathBuf, crate::pipeline::target::TextureFormat, u32), Arc<Texture2D>>,
    pub(super) files: Vec<PathBuf>,
}

impl Inputs<'_> {
    pub(super) fn file(&mut self, name: &Path) -> PathBuf {
        let f = self.base.join(name);
        self.files.push(f.clone());
        f
    }
}

pub(super) fn finite(v: &[f32], what: &str, path: &Path) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be finite")).with_key(what))
    }
}

/// Finite, and no component larger than `max` in magnitude (docs/DESIGN.md §10).
pub(super) fn bounded(v: &[f32], max: f32, what: &str, path: &Path) -> Result<()> {
    finite(v, what, path)?;
    if v.iter().all(|c| c.abs() <= max) {
        Ok(())
    } else {
        Err(Error::scene(path, format!("{what} must be within -{max:e}..={max:e}")).with_key(what))
    }
}
