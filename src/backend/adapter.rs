//! The instance and its one adapter (docs/DESIGN.md §13.1): what the oracle advertises, and nothing
//! it cannot do. Compute is absent from the downlevel flags, features list only what is implemented,
//! and a surface can be made but supports no format.

use std::future::ready;
use std::pin::Pin;
use std::sync::Arc;

use wgpu::custom::{
    AdapterInterface, DispatchAdapter, DispatchDevice, DispatchQueue, DispatchSurface, InstanceInterface,
    RequestAdapterFuture, RequestDeviceFuture, SurfaceInterface, SurfaceOutputDetailInterface,
};

use crate::backend::caps::{features, info, limits};
use crate::backend::device::Device;
use crate::backend::queue::Queue;
use crate::backend::shared::DeviceShared;
use crate::RasterConfig;

/// The instance `backend::instance_with` wraps.
#[derive(Debug)]
pub(crate) struct Instance {
    pub config: RasterConfig,
}

/// The oracle as an adapter.
#[derive(Debug)]
pub(crate) struct Adapter {
    pub config: RasterConfig,
}

impl InstanceInterface for Instance {
    fn new(_desc: wgpu::InstanceDescriptor) -> Self {
        Instance { config: RasterConfig::default() }
    }

    unsafe fn create_surface(
        &self,
        _target: wgpu::SurfaceTargetUnsafe,
    ) -> Result<DispatchSurface, wgpu::CreateSurfaceError> {
        Ok(DispatchSurface::custom(Surface))
    }

    fn request_adapter(&self, options: &wgpu::RequestAdapterOptions<'_, '_>) -> Pin<Box<dyn RequestAdapterFuture>> {
        let _ = options;
        Box::pin(ready(Ok(DispatchAdapter::custom(Adapter { config: self.config }))))
    }

    fn poll_all_devices(&self, _force_wait: bool) -> bool {
        true
    }

    fn wgsl_language_features(&self) -> wgpu::WgslLanguageFeatures {
        wgpu::WgslLanguageFeatures::PointerCompositeAccess | wgpu::WgslLanguageFeatures::Packed4x8IntegerDotProduct
    }

    fn enumerate_adapters(&self, _backends: wgpu::Backends) -> Pin<Box<dyn wgpu::custom::EnumerateAdapterFuture>> {
        Box::pin(ready(vec![DispatchAdapter::custom(Adapter { config: self.config })]))
    }
}

impl AdapterInterface for Adapter {
    fn request_device(&self, desc: &wgpu::DeviceDescriptor<'_>) -> Pin<Box<dyn RequestDeviceFuture>> {
        let missing = desc.required_features - features();
        if !missing.is_empty() {
            let e = wgpu::RequestDeviceError::from_message(format!(
                "skyrast: the adapter does not support the requested features {missing:?}"
            ));
            return Box::pin(ready(Err(e)));
        }
        let mut over = Vec::new();
        desc.required_limits.check_limits_with_fail_fn(&limits(), false, |name, requested, allowed| {
            over.push(format!("{name} = {requested} (at most {allowed})"));
        });
        if !over.is_empty() {
            let e = wgpu::RequestDeviceError::from_message(format!(
                "skyrast: requested limits exceed the adapter's: {}",
                over.join(", ")
            ));
            return Box::pin(ready(Err(e)));
        }
        let shared = Arc::new(DeviceShared::new(self.config, desc.required_features, desc.required_limits.clone()));
        let device = DispatchDevice::custom(Device { shared: shared.clone() });
        let queue = DispatchQueue::custom(Queue { shared });
        Box::pin(ready(Ok((device, queue))))
    }

    fn is_surface_supported(&self, _surface: &DispatchSurface) -> bool {
        false
    }

    fn features(&self) -> wgpu::Features {
        features()
    }

    fn limits(&self) -> wgpu::Limits {
        limits()
    }

    fn downlevel_capabilities(&self) -> wgpu::DownlevelCapabilities {
        crate::backend::caps::downlevel()
    }

    fn get_info(&self) -> wgpu::AdapterInfo {
        info()
    }

    fn get_texture_format_features(&self, format: wgpu::TextureFormat) -> wgpu::TextureFormatFeatures {
        crate::backend::formats::format_features(format)
    }

    fn get_presentation_timestamp(&self) -> wgpu::PresentationTimestamp {
        wgpu::PresentationTimestamp::INVALID_TIMESTAMP
    }

    fn cooperative_matrix_properties(&self) -> Vec<wgpu::wgt::CooperativeMatrixProperties> {
        Vec::new()
    }
}

/// A surface: the oracle presents nothing, so it supports no format and cannot be configured.
#[derive(Debug)]
pub(crate) struct Surface;

impl SurfaceInterface for Surface {
    fn get_capabilities(&self, _adapter: &DispatchAdapter) -> wgpu::SurfaceCapabilities {
        wgpu::SurfaceCapabilities::default()
    }

    fn configure(&self, device: &DispatchDevice, _config: &wgpu::SurfaceConfiguration) {
        if let Some(d) = device.as_custom::<Device>() {
            d.shared.errors.report(crate::backend::error::validation(
                "Surface::configure",
                "the skyrast adapter has no surfaces (render into a texture and read it back)",
            ));
        }
    }

    fn get_current_texture(
        &self,
    ) -> (Option<wgpu::custom::DispatchTexture>, wgpu::SurfaceStatus, wgpu::custom::DispatchSurfaceOutputDetail) {
        (None, wgpu::SurfaceStatus::Lost, wgpu::custom::DispatchSurfaceOutputDetail::custom(SurfaceOutput))
    }
}

/// The detail of a surface output that never exists.
#[derive(Debug)]
pub(crate) struct SurfaceOutput;

impl SurfaceOutputDetailInterface for SurfaceOutput {
    fn texture_discard(&self) {}
    fn texture_release(&self) {}
}
