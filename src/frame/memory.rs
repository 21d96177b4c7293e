//! What a frame will allocate, from its plan, before it allocates anything (docs/DESIGN.md §10).
//!
//! The estimate counts what stays alive together: the scene's own textures, sky and meshes; every
//! shadow cube and dynamic environment (they live until the camera's view is drawn); the largest
//! single view's colour and depth targets with the copy a cube face keeps of them; and the cube a bake
//! fills. It errs high by design: a refusal names the figure and the largest item, and the budget is
//! raised with `--max-memory` ([`crate::RasterConfig::max_memory`]).

use std::collections::HashSet;

use crate::cube::CubeFace;
use crate::frame::plan::FramePlan;
use crate::limits::{texels_bytes, MemoryEstimate, TEXEL_BYTES};
use crate::render::material::MeshVertex;
use crate::scene::Scene;

impl Scene {
    /// The scene's own bulk memory: the sky's cube and mips, each texture and mesh once however many
    /// objects share it.
    pub fn resident_memory(&self) -> MemoryEstimate {
        let mut m = MemoryEstimate::new();
        if let Some(sky) = &self.sky {
            let cube_bytes = |cube: &crate::cube::CubeTexture| -> u64 {
                (0..cube.level_count()).map(|k| 6 * texels_bytes(cube.level(k).size(), cube.level(k).size(), 1)).sum()
            };
            m.add("the sky cube map and its mips", cube_bytes(&sky.cube));
            for layer in &sky.layers {
                m.add("a sky layer's cube map and its mips", cube_bytes(&layer.cube));
            }
        }
        let mut seen = HashSet::new();
        for ob in &self.objects {
            if let Some((tex, _)) = &ob.material.texture {
                if seen.insert(std::sync::Arc::as_ptr(tex) as usize) {
                    let bytes: u64 = (0..tex.level_count())
                        .map(|k| {
                            let (w, h, _) = tex.level_texels(k);
                            texels_bytes(w, h, 1)
                        })
                        .sum();
                    m.add(format!("texture {}x{}", tex.width(), tex.height()), bytes);
                }
            }
            if seen.insert(std::sync::Arc::as_ptr(&ob.vertices) as usize) {
                let bytes =
                    ob.vertices.len() as u64 * std::mem::size_of::<MeshVertex>() as u64 + ob.indices.len() as u64 * 4;
                m.add("meshes", bytes);
            }
        }
        m
    }

    /// What executing `plan` allocates beyond the scene: shadow cubes and environments with their
    /// mips, kept for the frame, and the largest view's targets and face copy, one view at a time.
    pub fn plan_memory(&self, plan: &FramePlan) -> MemoryEstimate {
        let mut m = MemoryEstimate::new();
        for s in &plan.shadows {
            m.add(format!("shadow cube {}x{}", s.size, s.size), 6 * 4 * face(s.size));
        }
        for e in &plan.environments {
            let n = e.size;
            let levels = crate::texture::mip_count(e.mip_levels, n, n);
            m.add(format!("dynamic environment {n}x{n}, {levels} levels"), 6 * texels_bytes(n, n, levels));
        }
        let shadow_views = plan.shadows.iter().flat_map(|s| &s.faces);
        let views = shadow_views.chain(plan.environments.iter().flat_map(|e| &e.faces)).chain(&plan.views);
        // Colour (four f32) and depth (one f32), and for a cube or shadow face the copy it keeps.
        let per_view = views
            .map(|v| {
                let copy = if v.target == crate::frame::plan::ViewTarget::Camera { 0 } else { TEXEL_BYTES };
                pixels(v.width, v.height) * (TEXEL_BYTES + 4 + copy)
            })
            .max();
        if let Some(bytes) = per_view {
            m.add("one view's colour and depth targets", bytes);
        }
        m
    }

    /// Everything [`render`](Self::render) allocates: [`resident_memory`](Self::resident_memory) and
    /// [`plan_memory`](Self::plan_memory) of [`plan`](Self::plan).
    pub fn memory_estimate(&self) -> MemoryEstimate {
        let mut m = self.resident_memory();
        m.extend(self.plan_memory(&self.plan()));
        m
    }

    /// Everything [`bake_cube`](Self::bake_cube) from `at` at `size` allocates, the baked cube included.
    pub fn bake_memory_estimate(&self, at: glam::Vec3, size: u32) -> MemoryEstimate {
        let mut m = self.resident_memory();
        m.extend(self.plan_memory(&self.plan_bake(at, size)));
        m.add(format!("the baked cube {size}x{size}"), CubeFace::ALL.len() as u64 * face(size) * TEXEL_BYTES);
        m
    }
}

fn pixels(w: u32, h: u32) -> u64 {
    u64::from(w) * u64::from(h)
}

fn face(n: u32) -> u64 {
    pixels(n, n)
}

/// Bytes of writing a `width` x `height` image of `bytes_per_pixel`: the image and its encoding,
/// which for PNG and EXR stays within the raw size plus headers.
#[must_use]
pub fn image_output_bytes(width: u32, height: u32, bytes_per_pixel: u64) -> u64 {
    2 * pixels(width, height) * bytes_per_pixel + 4096
}
