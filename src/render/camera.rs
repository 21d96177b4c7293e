//! The camera: a right-handed look-at view and a wgpu/D3D-style perspective projection (depth 0..1).
//!
//! Matrices are built once per frame (this is where trigonometry is allowed); everything per vertex
//! and per pixel then uses [`crate::math`].

use glam::{Mat3, Mat4, Vec3};

use crate::error::{Error, Result};

/// A perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Where the camera is.
    pub position: Vec3,
    /// The point it looks at.
    pub target: Vec3,
    /// Which way is up.
    pub up: Vec3,
    /// Vertical field of view, in degrees.
    pub fov_y_degrees: f32,
    /// Near plane distance (depth 0).
    pub near: f32,
    /// Far plane distance (depth 1).
    pub far: f32,
    /// An application's own matrices, in place of position, target, up and the field of view (near
    /// and far then only set cube-face views: baking and dynamic environments).
    pub matrices: Option<CameraMatrices>,
}

/// A camera as an application has it: world to view and view to clip (column-major, glam's order;
/// clip z in 0..w as wgpu and D3D).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    /// World to view.
    pub view: Mat4,
    /// View to clip.
    pub projection: Mat4,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            position: Vec3::ZERO,
            target: Vec3::NEG_Z,
            up: Vec3::Y,
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 100.0,
            matrices: None,
        }
    }
}

impl Camera {
    /// Checks that the camera describes a real view: finite values, a field of view in (0, 180),
    /// 0 < near < far, a target apart from the position and an up not along the view direction.
    pub fn validate(&self) -> Result<()> {
        if let Some(m) = &self.matrices {
            return validate_matrices(m, self.near, self.far);
        }
        let finite = self.position.is_finite()
            && self.target.is_finite()
            && self.up.is_finite()
            && self.fov_y_degrees.is_finite()
            && self.near.is_finite()
            && self.far.is_finite();
        if !finite {
            return Err(Error::InvalidArgument("camera values must be finite".into()));
        }
        let max = crate::limits::MAX_COORDINATE;
        if self.position.abs().max_element() > max || self.target.abs().max_element() > max {
            return Err(Error::InvalidArgument(format!(
                "camera position and target must be within -{max:e}..={max:e} in each coordinate"
            )));
        }
        if !(self.fov_y_degrees > 0.0 && self.fov_y_degrees < 180.0) {
            return Err(Error::InvalidArgument(format!(
                "camera fov_y_degrees = {} must be within (0, 180)",
                self.fov_y_degrees
            )));
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return Err(Error::InvalidArgument(format!(
                "camera needs 0 < near < far; got near = {}, far = {}",
                self.near, self.far
            )));
        }
        let forward = self.target - self.position;
        if forward.length_squared() == 0.0 {
            return Err(Error::InvalidArgument("camera target equals its position".into()));
        }
        if forward.cross(self.up).length_squared() <= 1e-12 * forward.length_squared() * self.up.length_squared() {
            return Err(Error::InvalidArgument("camera up is zero or parallel to the view direction".into()));
        }
        Ok(())
    }

    /// World to view, right-handed: the camera looks down -Z, +Y up (glam 0.34's
    /// `camera::rh::view::look_at_mat4`, formerly `Mat4::look_at_rh`).
    #[must_use]
    pub fn view(&self) -> Mat4 {
        match &self.matrices {
            Some(m) => m.view,
            None => glam::camera::rh::view::look_at_mat4(self.position, self.target, self.up),
        }
    }

    /// Where the eye is in the world: the position, or where the view matrix puts the origin of
    /// view space.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        match &self.matrices {
            Some(m) => m.view.inverse().w_axis.truncate(),
            None => self.position,
        }
    }

    /// The view matrix with its translation removed: what the sky's vertex shader uses, so the box
    /// stays centred on the camera however it moves.
    #[must_use]
    pub fn view_without_translation(&self) -> Mat4 {
        Mat4::from_mat3(Mat3::from_mat4(self.view()))
    }

    /// View to clip, clip z in 0..w and y up as wgpu and D3D (glam 0.34's
    /// `camera::rh::proj::directx::perspective`, formerly `Mat4::perspective_rh`).
    #[must_use]
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match &self.matrices {
            Some(m) => m.projection,
            None => glam::camera::rh::proj::directx::perspective(
                self.fov_y_degrees.to_radians(),
                aspect,
                self.near,
                self.far,
            ),
        }
    }
}

/// Matrices a frame can be drawn with: finite, invertible, the eye within the coordinate bound.
fn validate_matrices(m: &CameraMatrices, near: f32, far: f32) -> Result<()> {
    let bad = |what: &str| Err(Error::InvalidArgument(format!("camera {what}")));
    if !(m.view.is_finite() && m.projection.is_finite()) {
        return bad("view and projection must be finite");
    }
    for (name, mat) in [("view", m.view), ("projection", m.projection)] {
        // Invertible, and well enough that the inverse is finite: the sky and the eye need it.
        let det = f64::from(mat.determinant());
        if !(det.abs() > 1e-30) || !mat.inverse().is_finite() {
            return bad(&format!("{name} matrix is not invertible (determinant {det:e})"));
        }
    }
    let max = crate::limits::MAX_COORDINATE;
    let eye = m.view.inverse().w_axis.truncate();
    if !(eye.abs().max_element() <= max) {
        return bad(&format!("view matrix puts the eye outside -{max:e}..={max:e}"));
    }
    if !(near > 0.0 && far > near) {
        return bad(&format!("needs 0 < near < far for cube-face views; got near = {near}, far = {far}"));
    }
    Ok(())
}
