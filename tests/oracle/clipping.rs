//! Homogeneous clipping and the guard band (docs/DESIGN.md §2.2), with geometry whose exact coverage is known.

use glam::Vec4;
use skyrast::pipeline::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, CompareFunction, DepthState, PipelineState,
    PrimitiveState, Quad, RenderPass, Shader,
};
use skyrast::{ColorTarget, DepthTarget, RasterConfig, TextureFormat};

/// Vertices are clip positions; every fragment adds 1 to red, so red counts coverage.
struct Count;

impl Shader for Count {
    type Vertex = [f32; 4];
    type Varyings = [f32; 1];
    fn vertex(&self, v: &[f32; 4]) -> (Vec4, [f32; 1]) {
        (Vec4::from_array(*v), [0.0])
    }
    fn fragment(&self, _: &Quad<[f32; 1]>) -> [Vec4; 4] {
        [Vec4::new(1.0, 0.0, 0.0, 1.0); 4]
    }
}

const ADD: BlendState = BlendState {
    color: BlendComponent {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::One,
        operation: BlendOperation::Add,
    },
    alpha: BlendComponent::REPLACE,
};

fn pipeline(depth: Option<DepthState>, unclipped_depth: bool) -> PipelineState {
    PipelineState {
        primitive: PrimitiveState { unclipped_depth, ..PrimitiveState::DEFAULT },
        depth,
        blend: Some(ADD),
        blend_constant: [0.0; 4],
    }
}

/// Draws and returns per-pixel coverage counts and the statistics.
fn draw(
    w: u32,
    h: u32,
    verts: &[[f32; 4]],
    pipe: PipelineState,
) -> (Vec<u32>, skyrast::PipelineStatistics, DepthTarget) {
    let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    let mut depth = DepthTarget::try_new(w, h, 1.0).unwrap();
    let indices: Vec<u32> = (0..verts.len() as u32).collect();
    let stats = {
        let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
        pass.draw(&pipe, &Count, verts, &indices).unwrap()
    };
    (color.texels().iter().map(|t| t[0] as u32).collect(), stats, depth)
}

#[test]
fn a_triangle_far_beyond_the_guard_band_covers_the_viewport_once() {
    // NDC coordinates of +-1e6: millions of pixels outside the viewport, far past the guard band.
    let big = 1.0e6;
    let verts = [
        [-big, -big, 0.5, 1.0],
        [big, -big, 0.5, 1.0],
        [-big, big, 0.5, 1.0],
        [big, -big, 0.5, 1.0],
        [big, big, 0.5, 1.0],
        [-big, big, 0.5, 1.0],
    ];
    let (cov, stats, depth) = draw(61, 37, &verts, pipeline(None, false));
    assert!(cov.iter().all(|&c| c == 1), "every pixel exactly once");
    assert_eq!(stats.primitives_clipped, 2);
    assert_eq!(stats.fragments_rasterized, 61 * 37);
    assert!(depth.texels().iter().all(|&d| d == 1.0), "no depth state: nothing written");
}

#[test]
fn geometry_behind_the_camera_is_clipped_at_the_near_plane() {
    // A floor at y = -1 from 1000 behind the camera to 1000 in front, in a 90-degree view. Its horizon
    // is the screen's middle row; only rows below it may be covered.
    let (w, h) = (64u32, 48u32);
    let camera = skyrast::Camera {
        position: glam::Vec3::ZERO,
        target: glam::Vec3::NEG_Z,
        up: glam::Vec3::Y,
        fov_y_degrees: 90.0,
        near: 0.1,
        far: 5000.0,
        matrices: None,
    };
    let vp = camera.projection(w as f32 / h as f32) * camera.view();
    let corner = |x: f32, z: f32| (vp * Vec4::new(x, -1.0, z, 1.0)).to_array();
    let (a, b, c, d) =
        (corner(-1000.0, 1000.0), corner(1000.0, 1000.0), corner(1000.0, -1000.0), corner(-1000.0, -1000.0));
    let (cov, stats, _) = draw(w, h, &[a, b, c, a, c, d], pipeline(Some(DepthState::LESS), false));
    assert!(stats.primitives_clipped >= 1, "the floor crosses the near plane");
    for y in 0..h {
        for x in 0..w {
            let c = cov[(y * w + x) as usize];
            assert!(c <= 1, "({x}, {y}) covered {c} times");
            if y < h / 2 {
                assert_eq!(c, 0, "({x}, {y}) is above the horizon");
            }
        }
    }
    // Well below the horizon (the floor's far edge is 1000 away, ~0.05 px above the middle) all is floor.
    assert!((h / 2 + 1..h).all(|y| (0..w).all(|x| cov[(y * w + x) as usize] == 1)));
}

#[test]
fn the_far_plane_clips_unless_depth_is_unclipped() {
    // A full-screen quad whose depth runs from 0.5 (left) to 1.5 (right) at w = 1.
    let quad = [
        [-1.0, -1.0, 0.5, 1.0],
        [1.0, -1.0, 1.5, 1.0],
        [1.0, 1.0, 1.5, 1.0],
        [-1.0, -1.0, 0.5, 1.0],
        [1.0, 1.0, 1.5, 1.0],
        [-1.0, 1.0, 0.5, 1.0],
    ];
    let (w, h) = (40u32, 8u32);
    let always = Some(DepthState { depth_compare: CompareFunction::Always, depth_write_enabled: true });
    let (cov, stats, depth) = draw(w, h, &quad, pipeline(always, false));
    // z = 1 at x_ndc = 0: pixel centres left of the middle are kept, right of it clipped.
    for y in 0..h {
        for x in 0..w {
            let expect = u32::from(x < w / 2);
            assert_eq!(cov[(y * w + x) as usize], expect, "({x}, {y})");
        }
    }
    assert_eq!(stats.primitives_clipped, 2);
    assert!(depth.texels().iter().all(|&d| d <= 1.0));

    let (cov, _, depth) = draw(w, h, &quad, pipeline(always, true));
    assert!(cov.iter().all(|&c| c == 1), "unclipped depth keeps the whole quad");
    assert_eq!(depth.depth(w - 1, 0), 1.0, "...with depth clamped to 1.0");
    assert!(depth.depth(0, 0) > 0.5 && depth.depth(0, 0) < 0.53);
}

#[test]
fn a_triangle_entirely_behind_the_camera_draws_nothing() {
    let tri = [[-0.5, -0.5, -0.2, -1.0], [0.5, -0.5, -0.2, -1.0], [0.0, 0.5, -0.2, -1.0]];
    let (cov, stats, _) = draw(16, 16, &tri, pipeline(None, false));
    assert!(cov.iter().all(|&c| c == 0));
    assert_eq!(stats.primitives_clipped, 1);
    assert_eq!(stats.primitives_rasterized, 0);
}

#[test]
fn draw_rejects_bad_index_lists() {
    let mut color = ColorTarget::try_new(4, 4, TextureFormat::Rgba8Unorm).unwrap();
    let mut pass = RenderPass::try_new(&mut color, None, RasterConfig::default()).unwrap();
    let v = [[0.0f32; 4]; 3];
    assert!(pass.draw(&pipeline(None, false), &Count, &v, &[0, 1]).is_err(), "not a whole triangle");
    assert!(pass.draw(&pipeline(None, false), &Count, &v, &[0, 1, 3]).is_err(), "index out of range");
    assert!(pass.draw(&pipeline(Some(DepthState::LESS), false), &Count, &v, &[0, 1, 2]).is_err(), "no depth buffer");
}

/// `primitives_clipped` counts triangles that cross a plane (Vulkan's clipper statistics), not those
/// inside or only touching one: a triangle inside, one with a vertex exactly on the far plane
/// (`z = w`, the sky's depth) and one with a vertex exactly on the near plane (`z = 0`) are drawn
/// whole and not counted; one crossing the near plane is.
#[test]
fn only_triangles_crossing_a_plane_count_as_clipped() {
    let always = Some(DepthState { depth_compare: CompareFunction::Always, depth_write_enabled: true });
    let inside = [[-0.5, -0.5, 0.5, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, 0.5, 1.0]];
    let on_far = [[-0.5, -0.5, 1.0, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, 2.0, 2.0]];
    let on_near = [[-0.5, -0.5, 0.0, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, 0.25, 1.0]];
    let crossing = [[-0.5, -0.5, -0.5, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, 0.5, 1.0]];
    let cases =
        [("inside", inside, 0, 1), ("on far", on_far, 0, 1), ("on near", on_near, 0, 1), ("crossing", crossing, 1, 2)];
    for (what, tri, clipped, rasterized) in cases {
        let (cov, stats, _) = draw(32, 32, &tri, pipeline(always, false));
        assert_eq!(stats.primitives_clipped, clipped, "{what}");
        // The crossing triangle's visible part is a quadrilateral: two triangles.
        assert_eq!(stats.primitives_rasterized, rasterized, "{what}");
        assert!(cov.contains(&1), "{what}");
    }
}
