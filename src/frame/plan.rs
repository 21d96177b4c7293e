//! The frame plan: what a frame draws and in which order, worked out once from a [`Scene`] for every
//! renderer (docs/DESIGN.md §6). The CPU oracle (`frame.rs`) and the GPU path (`gpu/`) only execute
//! a plan, so they cannot disagree about passes, views, draw order or pipeline state, and every draw
//! has a typed [`DrawId`] by which its statistics are found.
//!
//! A plan is: the shadow cubes of shadowed point lights (six depth-only views each), the dynamic
//! environments of reflective objects that ask for one (six colour views each, then a mip chain),
//! and the views the caller asked for (the camera's, or six faces baked from a point). Execute them
//! in that order: environments read the shadow cubes, the final views read both.
//!
//! The plan also says once what executors would otherwise each work out from the scene: every view's
//! attachments (formats, how they load and store) and every draw's inputs (the environment a
//! reflection samples, the sky's rotations as the matrices the shaders apply). Executors read those
//! here, and the scene only for what is drawn (meshes, materials, lights, textures).

use glam::{Mat3, Vec3};

use crate::cube::CubeFace;
use crate::pipeline::state::{CompareFunction, DepthState, FrontFace, PipelineState};
use crate::pipeline::target::{DepthFormat, TextureFormat};
use crate::render::light::{LightKind, SHADOW_FAR, SHADOW_NEAR};
use crate::render::sky::SkyOrder;
use crate::render::view::View;
use crate::scene::Scene;
use crate::texture::sampler::Sampler;

/// The pass a draw belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Pass {
    /// Depth-only cube shadow maps of point lights.
    Shadow,
    /// Cube maps rendered from reflective objects (`env = "dynamic"`).
    Environment,
    /// Objects without blending, in file order.
    Opaque,
    /// The sky box.
    Sky,
    /// Blended objects, back to front.
    Transparent,
}

impl Pass {
    /// The pass's name in statistics tables.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Pass::Shadow => "shadow",
            Pass::Environment => "environment",
            Pass::Opaque => "opaque",
            Pass::Sky => "sky",
            Pass::Transparent => "transparent",
        }
    }
}

/// What one draw draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DrawItem {
    /// The sky box.
    Sky,
    /// An index into `Scene::objects`.
    Object(usize),
}

/// Where a view's draws go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewTarget {
    /// The frame the camera sees.
    Camera,
    /// One face of a cube map baked from a point ([`Scene::bake_cube`]).
    BakeFace(CubeFace),
    /// One face of a point light's shadow cube; `light` indexes `Scene::lights`.
    ShadowFace {
        /// The light.
        light: usize,
        /// The face.
        face: CubeFace,
    },
    /// One face of a reflective object's dynamic environment; `object` indexes `Scene::objects`.
    EnvironmentFace {
        /// The reflective object.
        object: usize,
        /// The face.
        face: CubeFace,
    },
}

/// How an attachment starts a view, as wgpu's `LoadOp`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadOp<V> {
    /// Every texel set to the value (linear RGBA for colour, a depth for depth).
    Clear(V),
    /// What the texture held; a texture nothing wrote yet holds zeros (wgpu initialises it so).
    Load,
}

/// What happens to an attachment at the end of a view, as wgpu's `StoreOp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreOp {
    /// Kept: read later in the frame, or the frame's result.
    Store,
    /// Not needed after the view (a cube face's depth buffer).
    Discard,
}

/// An attachment's load and store, as wgpu's `Operations`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operations<V> {
    /// How it starts.
    pub load: LoadOp<V>,
    /// How it ends.
    pub store: StoreOp,
}

/// A view's colour attachment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorAttachment {
    /// Its format: the scene's for the camera and baked faces, `rgba16float` for dynamic
    /// environments whatever the scene's output format.
    pub format: TextureFormat,
    /// Its load (a linear RGBA clear) and store.
    pub ops: Operations<[f32; 4]>,
}

/// A view's depth attachment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthAttachment {
    /// Its format: the scene's for colour views, `depth32float` for shadow faces.
    pub format: DepthFormat,
    /// Its load and store.
    pub ops: Operations<f32>,
}

/// What a view draws into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachments {
    /// The colour attachment; `None` for depth-only views (shadow faces).
    pub color: Option<ColorAttachment>,
    /// The depth attachment.
    pub depth: DepthAttachment,
}

/// The cube map a reflection samples, resolved by the plan: the object's own dynamic environment
/// where it has one and the view is not one of the environments (no recursion), else the sky with
/// the sky's rotation, else nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Environment {
    /// Nothing to reflect: no sky and no dynamic environment.
    None,
    /// The sky's cube map, through its sampler; directions turned by `rotation` (world to sky, the
    /// matrix the shader applies; `None`: unrotated, applied as no product).
    Sky {
        /// World-to-sky rotation.
        rotation: Option<Mat3>,
        /// The sky's sampler.
        sampler: Sampler,
    },
    /// The dynamic environment of `Scene::objects[object]`, rendered earlier in the frame.
    Dynamic {
        /// The reflective object whose environment it is.
        object: usize,
        /// The sampler its reflection uses.
        sampler: Sampler,
    },
}

/// What a draw reads besides its mesh, material and the lights, resolved by the plan.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawInputs {
    /// The sky box: the world-to-sky rotation of each of its cube maps, the sky's first, then its
    /// layers' in order (`None`: unrotated).
    Sky {
        /// One per cube map.
        rotations: Vec<Option<Mat3>>,
    },
    /// An object.
    Object {
        /// What its reflection samples (`Environment::None` in depth-only views).
        env: Environment,
    },
}

/// A draw's identity in a frame: which pass, which view, what is drawn. Both renderers report their
/// statistics under these ids, so they can be matched one to one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DrawId {
    /// The pass it belongs to.
    pub pass: Pass,
    /// The view it draws into.
    pub target: ViewTarget,
    /// What it draws.
    pub item: DrawItem,
}

impl DrawId {
    /// A person's name for the draw, e.g. `sky`, `object 1 (sphere)`, `object 2 (cube) into shadow
    /// px`, `sky (face nz) for object 1 (sphere)`.
    #[must_use]
    pub fn label(&self, scene: &Scene) -> String {
        let item = match self.item {
            DrawItem::Sky => "sky".to_string(),
            DrawItem::Object(i) => scene.objects.get(i).map_or_else(|| format!("object {}", i + 1), |o| o.name.clone()),
        };
        match self.target {
            ViewTarget::Camera => item,
            ViewTarget::BakeFace(face) => format!("{item} (face {})", face.short_name()),
            ViewTarget::ShadowFace { face, .. } => format!("{item} into shadow {}", face.short_name()),
            ViewTarget::EnvironmentFace { object, face } => {
                let owner = DrawItem::Object(object);
                let owner = DrawId { pass: self.pass, target: ViewTarget::Camera, item: owner }.label(scene);
                format!("{item} (face {}) for {owner}", face.short_name())
            }
        }
    }
}

/// One draw of a view: its id, the pipeline state it runs with, already as the view needs it
/// (front face flipped in mirrored cube-face views; depth-only state in shadow faces), and its
/// inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedDraw {
    /// The draw.
    pub id: DrawId,
    /// Its pipeline state, as the view needs it.
    pub pipeline: PipelineState,
    /// What it reads.
    pub inputs: DrawInputs,
}

/// One view: a point of view, a target of `width` x `height`, and its draws in order.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewPlan {
    /// Where it draws.
    pub target: ViewTarget,
    /// The point of view.
    pub view: View,
    /// Target width in pixels.
    pub width: u32,
    /// Target height in pixels.
    pub height: u32,
    /// What it draws into.
    pub attachments: Attachments,
    /// Its draws, in order.
    pub draws: Vec<PlannedDraw>,
}

impl ViewPlan {
    /// The colour attachment's format, for the colour views every colour pass draws into.
    ///
    /// # Panics
    /// On a depth-only view: the plan gives colour draws only to views with colour.
    #[must_use]
    pub fn color_format(&self) -> TextureFormat {
        self.attachments.color.expect("colour passes draw only into colour views").format
    }
}

/// A shadowed point light's depth cube.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowPlan {
    /// Index into `Scene::lights`.
    pub light: usize,
    /// The light's position.
    pub at: Vec3,
    /// Face size in texels.
    pub size: u32,
    /// The six faces, +X -X +Y -Y +Z -Z.
    pub faces: Vec<ViewPlan>,
}

/// A reflective object's dynamic environment: six faces from its centre without the object itself
/// (the other objects see the sky as their environment: no recursion), then its mip chain.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentPlan {
    /// Index into `Scene::objects`.
    pub object: usize,
    /// Face size in texels.
    pub size: u32,
    /// As the scene says (0 = the full chain).
    pub mip_levels: u32,
    /// The six faces, +X -X +Y -Y +Z -Z.
    pub faces: Vec<ViewPlan>,
}

/// Everything one frame draws, in execution order: shadows, environments, views.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    /// Shadow cubes, first.
    pub shadows: Vec<ShadowPlan>,
    /// Dynamic environments, next.
    pub environments: Vec<EnvironmentPlan>,
    /// The final views, last.
    pub views: Vec<ViewPlan>,
}

impl FramePlan {
    /// Every draw's id, in the order a renderer executes them.
    pub fn draw_ids(&self) -> impl Iterator<Item = DrawId> + '_ {
        let shadow = self.shadows.iter().flat_map(|s| &s.faces);
        let env = self.environments.iter().flat_map(|e| &e.faces);
        shadow.chain(env).chain(&self.views).flat_map(|v| v.draws.iter().map(|d| d.id))
    }
}

/// A pipeline as seen through `view`: mirrored views flip the front face so culling keeps the same
/// surfaces.
fn through(view: &View, p: &PipelineState) -> PipelineState {
    let mut p = *p;
    if view.mirrored {
        p.primitive.front_face = match p.primitive.front_face {
            FrontFace::Ccw => FrontFace::Cw,
            FrontFace::Cw => FrontFace::Ccw,
        };
    }
    p
}

impl Scene {
    /// The plan of the frame the camera sees.
    #[must_use]
    pub fn plan(&self) -> FramePlan {
        let view = View::from_camera(&self.camera, self.width, self.height);
        let main = self.color_view(ViewTarget::Camera, view, self.width, self.height, None);
        FramePlan { shadows: self.shadow_plans(), environments: self.environment_plans(), views: vec![main] }
    }

    /// The plan of a cube map baked from `at`: six `size` x `size` faces, +X -X +Y -Y +Z -Z, each
    /// oriented so that sampling the result in direction d gives what `at` sees in direction d.
    #[must_use]
    pub fn plan_bake(&self, at: Vec3, size: u32) -> FramePlan {
        let views = CubeFace::ALL
            .into_iter()
            .map(|face| {
                let view = View::cube_face(at, face, self.camera.near, self.camera.far);
                self.color_view(ViewTarget::BakeFace(face), view, size, size, None)
            })
            .collect();
        FramePlan { shadows: self.shadow_plans(), environments: self.environment_plans(), views }
    }

    /// The colour passes' draws as `view` sees them: opaque objects in file order, the sky after
    /// them (or before, for `order = "first"`), then transparent objects back to front by view depth
    /// (a stable sort: ties keep file order). `exclude` leaves one object out.
    fn draw_order(&self, view: &View, exclude: Option<usize>) -> Vec<(Pass, DrawItem)> {
        let visible = |i: &usize| Some(*i) != exclude;
        let mut order = Vec::with_capacity(self.objects.len() + 1);
        let sky_order = self.sky.as_ref().map(|s| s.order);
        if sky_order == Some(SkyOrder::First) {
            order.push((Pass::Sky, DrawItem::Sky));
        }
        order.extend(
            (0..self.objects.len())
                .filter(|i| visible(i) && self.objects[*i].blend.is_none())
                .map(|i| (Pass::Opaque, DrawItem::Object(i))),
        );
        if sky_order == Some(SkyOrder::Last) {
            order.push((Pass::Sky, DrawItem::Sky));
        }
        let mut transparent: Vec<(usize, f32)> = (0..self.objects.len())
            .filter(|i| visible(i) && self.objects[*i].blend.is_some())
            .map(|i| (i, view.depth_of(self.objects[i].center)))
            .collect();
        transparent.sort_by(|a, b| b.1.total_cmp(&a.1));
        order.extend(transparent.into_iter().map(|(i, _)| (Pass::Transparent, DrawItem::Object(i))));
        order
    }

    /// A colour view; draws of an environment face belong to the environment pass.
    fn color_view(&self, target: ViewTarget, view: View, width: u32, height: u32, exclude: Option<usize>) -> ViewPlan {
        let draws = self
            .draw_order(&view, exclude)
            .into_iter()
            .map(|(pass, item)| {
                let (state, inputs) = match item {
                    DrawItem::Sky => {
                        let sky = self.sky.as_ref().expect("a sky draw only when the scene has a sky");
                        (&sky.pipeline, DrawInputs::Sky { rotations: self.sky_rotations() })
                    }
                    DrawItem::Object(i) => {
                        (&self.objects[i].pipeline, DrawInputs::Object { env: self.environment(i, target) })
                    }
                };
                let pass = if matches!(target, ViewTarget::EnvironmentFace { .. }) { Pass::Environment } else { pass };
                PlannedDraw { id: DrawId { pass, target, item }, pipeline: through(&view, state), inputs }
            })
            .collect();
        let color_format = match target {
            ViewTarget::EnvironmentFace { .. } => TextureFormat::Rgba16Float,
            _ => self.format,
        };
        // A cube face's depth is not read after its view; the camera's is part of the frame.
        let depth_store = if target == ViewTarget::Camera { StoreOp::Store } else { StoreOp::Discard };
        let attachments = Attachments {
            color: Some(ColorAttachment {
                format: color_format,
                ops: Operations { load: LoadOp::Clear(self.clear_color), store: StoreOp::Store },
            }),
            depth: DepthAttachment {
                format: self.depth_format,
                ops: Operations { load: LoadOp::Clear(self.depth_clear), store: depth_store },
            },
        };
        ViewPlan { target, view, width, height, attachments, draws }
    }

    /// The world-to-sky rotation of each of the sky's cube maps (the sky's, then its layers').
    fn sky_rotations(&self) -> Vec<Option<Mat3>> {
        let Some(sky) = &self.sky else { return Vec::new() };
        std::iter::once(&sky.rotation)
            .chain(sky.layers.iter().map(|l| &l.rotation))
            .map(|r| r.inverse_at(self.time))
            .collect()
    }

    /// What object `i`'s reflection samples in a view into `target`: environments are rendered
    /// before the views that read them, and each sees the sky (no recursion).
    fn environment(&self, i: usize, target: ViewTarget) -> Environment {
        match (&self.objects[i].dynamic_env, &self.sky) {
            (Some(dynamic), _) if !matches!(target, ViewTarget::EnvironmentFace { .. }) => {
                Environment::Dynamic { object: i, sampler: dynamic.sampler }
            }
            (_, Some(sky)) => Environment::Sky { rotation: self.sky_inverse_rotation(), sampler: sky.sampler },
            _ => Environment::None,
        }
    }

    /// Shadow cubes of shadowed point lights, in light order: the opaque objects, depth only.
    fn shadow_plans(&self) -> Vec<ShadowPlan> {
        let mut plans = Vec::new();
        for (light, l) in self.lights.iter().enumerate() {
            let LightKind::Point { position } = l.kind else { continue };
            if l.shadow_map_size == 0 {
                continue;
            }
            let size = l.shadow_map_size;
            let faces = CubeFace::ALL
                .into_iter()
                .map(|face| {
                    let view = View::cube_face(position, face, SHADOW_NEAR, SHADOW_FAR);
                    let target = ViewTarget::ShadowFace { light, face };
                    let draws = (0..self.objects.len())
                        .filter(|&i| self.objects[i].blend.is_none())
                        .map(|i| {
                            let mut pipeline = through(&view, &self.objects[i].pipeline);
                            pipeline.depth =
                                Some(DepthState { depth_compare: CompareFunction::Less, depth_write_enabled: true });
                            pipeline.blend = None;
                            PlannedDraw {
                                id: DrawId { pass: Pass::Shadow, target, item: DrawItem::Object(i) },
                                pipeline,
                                inputs: DrawInputs::Object { env: Environment::None },
                            }
                        })
                        .collect();
                    // Depth only, cleared to the far plane; the depth is the shadow map.
                    let attachments = Attachments {
                        color: None,
                        depth: DepthAttachment {
                            format: DepthFormat::Depth32Float,
                            ops: Operations { load: LoadOp::Clear(1.0), store: StoreOp::Store },
                        },
                    };
                    ViewPlan { target, view, width: size, height: size, attachments, draws }
                })
                .collect();
            plans.push(ShadowPlan { light, at: position, size, faces });
        }
        plans
    }

    /// Dynamic environments, in object order.
    fn environment_plans(&self) -> Vec<EnvironmentPlan> {
        let mut plans = Vec::new();
        for (object, ob) in self.objects.iter().enumerate() {
            let Some(env) = &ob.dynamic_env else { continue };
            let faces = CubeFace::ALL
                .into_iter()
                .map(|face| {
                    let view = View::cube_face(ob.center, face, self.camera.near, self.camera.far);
                    self.color_view(
                        ViewTarget::EnvironmentFace { object, face },
                        view,
                        env.size,
                        env.size,
                        Some(object),
                    )
                })
                .collect();
            plans.push(EnvironmentPlan { object, size: env.size, mip_levels: env.mip_levels, faces });
        }
        plans
    }
}
