//! The queue (docs/DESIGN.md §13.3): buffer and texture writes, and submission, which runs each
//! command buffer to completion in order.

use std::sync::atomic::Ordering;
use std::sync::Arc;

use wgpu::custom::*;

use crate::backend::buffer::Buffer;
use crate::backend::error::{out_of_memory, validation};
use crate::backend::resource::*;
use crate::backend::shared::try_zeroed;
// ---------------------------------------------------------------------------------------------
// The queue

#[derive(Debug)]
pub(crate) struct Queue {
    pub shared: Arc<DeviceShared>,
}

#[derive(Debug)]
pub(crate) struct StagingBuffer(Vec<u8>);

impl QueueWriteBufferInterface for StagingBuffer {
    fn len(&self) -> usize {
        self.0.len()
    }

    unsafe fn write_slice(&mut self) -> wgpu::WriteOnly<'_, [u8]> {
        wgpu::WriteOnly::from_mut(&mut self.0[..])
    }
}

impl Queue {
    fn check_write(&self, buffer: &DispatchBuffer, offset: u64, size: u64) -> Result<Buffer, String> {
        let b = buffer.as_custom::<Buffer>().ok_or("not a skyrast buffer")?;
        b.usable("Queue::write_buffer")?;
        if !b.0.usage.contains(wgpu::BufferUsages::COPY_DST) {
            return Err(format!("the buffer lacks usage COPY_DST ({:?})", b.0.usage));
        }
        if !offset.is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT) || !size.is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT) {
            return Err(format!("offset {offset} and size {size} must be multiples of 4"));
        }
        if offset.checked_add(size).is_none_or(|e| e > b.0.size) {
            return Err(format!("{size} bytes at {offset} overrun the buffer's {} bytes", b.0.size));
        }
        Ok(b.clone())
    }

    fn write(&self, buffer: &DispatchBuffer, offset: u64, data: &[u8]) {
        match self.check_write(buffer, offset, data.len() as u64) {
            Ok(b) => {
                let mut d = b.0.data.write();
                d[offset as usize..offset as usize + data.len()].copy_from_slice(data);
            }
            Err(e) => self.shared.errors.report(validation("Queue::write_buffer", e)),
        }
    }
}

impl QueueInterface for Queue {
    fn write_buffer(&self, buffer: &DispatchBuffer, offset: u64, data: &[u8]) {
        self.write(buffer, offset, data);
    }

    fn create_staging_buffer(&self, size: wgpu::BufferSize) -> Option<DispatchQueueWriteBuffer> {
        let data = match try_zeroed(size.get()) {
            Ok(d) => d,
            Err(e) => {
                self.shared.errors.report(out_of_memory("Queue::write_buffer_with", e));
                return None;
            }
        };
        Some(DispatchQueueWriteBuffer::custom(StagingBuffer(data)))
    }

    fn validate_write_buffer(&self, buffer: &DispatchBuffer, offset: u64, size: wgpu::BufferSize) -> Option<()> {
        match self.check_write(buffer, offset, size.get()) {
            Ok(_) => Some(()),
            Err(e) => {
                self.shared.errors.report(validation("Queue::write_buffer_with", e));
                None
            }
        }
    }

    fn write_staging_buffer(&self, buffer: &DispatchBuffer, offset: u64, staging_buffer: &DispatchQueueWriteBuffer) {
        if let Some(s) = staging_buffer.as_custom::<StagingBuffer>() {
            self.write(buffer, offset, &s.0);
        }
    }

    fn write_texture(
        &self,
        texture: wgpu::TexelCopyTextureInfo<'_>,
        data: &[u8],
        data_layout: wgpu::TexelCopyBufferLayout,
        size: wgpu::Extent3d,
    ) {
        let result = (|| -> Result<(), String> {
            let t = texture.texture.as_custom::<Texture>().ok_or("not a skyrast texture")?;
            t.usable("Queue::write_texture")?;
            if !t.0.desc.usage.contains(wgpu::TextureUsages::COPY_DST) {
                return Err("the texture lacks usage COPY_DST".into());
            }
            let mut d = t.0.data.write().unwrap_or_else(std::sync::PoisonError::into_inner);
            let d = d.as_mut().ok_or("the texture is invalid")?;
            d.write(texture.mip_level, texture.origin, texture.aspect, data, data_layout, size)
        })();
        if let Err(e) = result {
            self.shared.errors.report(validation("Queue::write_texture", e));
        }
    }

    fn submit(&self, command_buffers: &mut dyn Iterator<Item = DispatchCommandBuffer>) -> u64 {
        for cb in command_buffers {
            if let Some(cb) = cb.as_custom::<crate::backend::record::CommandBuffer>() {
                match cb.execute(&self.shared) {
                    Ok(()) => {}
                    Err(e) if e.starts_with("out of memory") => {
                        self.shared.errors.report(out_of_memory("Queue::submit", e))
                    }
                    Err(e) => self.shared.errors.report(validation("Queue::submit", e)),
                }
            }
        }

        self.shared.submissions.fetch_add(1, Ordering::Relaxed) + 1
    }

    fn get_timestamp_period(&self) -> f32 {
        1.0
    }

    fn on_submitted_work_done(&self, callback: BoxSubmittedWorkDoneCallback) {
        // Work completes inside `submit`; the callback fires from the next poll, as wgpu fires it.
        self.shared.defer(Box::new(callback));
    }

    fn compact_blas(&self, _blas: &DispatchBlas) -> (Option<u64>, DispatchBlas) {
        self.shared
            .errors
            .report(validation("Queue::compact_blas", "ray tracing is not supported by the skyrast adapter"));
        (None, DispatchBlas::custom(Unsupported))
    }

    fn present(&self, _detail: &DispatchSurfaceOutputDetail) {}
}
