//! Pipeline statistics, like a GPU's pipeline-statistics query, counted per draw.

/// Counters for one draw (or a sum of draws). All counts are exact and independent of threads and tiles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct PipelineStatistics {
    /// Vertex shader invocations (one per vertex in the draw's vertex buffer).
    pub vertex_shader_invocations: u64,
    /// Triangles assembled from the index list.
    pub primitives_in: u64,
    /// Input triangles that crossed a clip plane (near, far or guard band), or were rejected by
    /// clipping or for non-finite positions.
    pub primitives_clipped: u64,
    /// Triangles (after clipping) discarded by the cull mode or for zero snapped area.
    pub primitives_culled: u64,
    /// Triangles that reached the rasterizer.
    pub primitives_rasterized: u64,
    /// Pixel centres covered by a triangle (before the depth test).
    pub fragments_rasterized: u64,
    /// Covered fragments that passed the depth test (all of them without a depth state).
    pub depth_passed: u64,
    /// Covered fragments that failed the depth test.
    pub depth_failed: u64,
    /// Fragments shaded and written: covered and depth-passed.
    pub fragments_shaded: u64,
    /// Helper lanes shaded to complete 2x2 quads.
    pub helper_invocations: u64,
}

impl std::ops::AddAssign for PipelineStatistics {
    fn add_assign(&mut self, o: Self) {
        self.vertex_shader_invocations += o.vertex_shader_invocations;
        self.primitives_in += o.primitives_in;
        self.primitives_clipped += o.primitives_clipped;
        self.primitives_culled += o.primitives_culled;
        self.primitives_rasterized += o.primitives_rasterized;
        self.fragments_rasterized += o.fragments_rasterized;
        self.depth_passed += o.depth_passed;
        self.depth_failed += o.depth_failed;
        self.fragments_shaded += o.fragments_shaded;
        self.helper_invocations += o.helper_invocations;
    }
}

impl std::ops::Add for PipelineStatistics {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}

impl std::fmt::Display for PipelineStatistics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "vertices {}, primitives in {}, clipped {}, culled {}, rasterized {}, fragments {}, \
             depth passed {}, depth failed {}, shaded {}, helpers {}",
            self.vertex_shader_invocations,
            self.primitives_in,
            self.primitives_clipped,
            self.primitives_culled,
            self.primitives_rasterized,
            self.fragments_rasterized,
            self.depth_passed,
            self.depth_failed,
            self.fragments_shaded,
            self.helper_invocations
        )
    }
}
