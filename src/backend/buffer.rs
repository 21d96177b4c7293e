//! Buffers (docs/DESIGN.md §13.2): bytes charged to the memory budget, mapping as wgpu-core has it
//! (`map_async` completes at the next poll), and mapped ranges that copy rather than alias.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use wgpu::custom::*;

use crate::backend::error::{lock, validation};
use crate::backend::shared::{Charge, DeviceShared};
// ---------------------------------------------------------------------------------------------
// Buffers

#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum MapState {
    Unmapped,
    /// `map_async` was called; the callback fires on the next poll.
    Pending(wgpu::MapMode, std::ops::Range<u64>),
    Mapped(wgpu::MapMode, std::ops::Range<u64>),
}

#[derive(Debug)]
pub(crate) struct BufferInner {
    pub size: u64,
    pub usage: wgpu::BufferUsages,
    pub data: RwLock<Vec<u8>>,
    pub map: Mutex<MapState>,
    pub destroyed: AtomicBool,
    pub shared: Arc<DeviceShared>,
    pub _charge: Option<Charge>,
    /// Created invalid (its error was reported then).
    pub invalid: bool,
}

/// A buffer: a handle on its shared storage.
#[derive(Debug, Clone)]
pub(crate) struct Buffer(pub Arc<BufferInner>);

impl Buffer {
    /// Whether it can be used by the GPU now (valid, not destroyed, not mapped).
    pub(crate) fn usable(&self, call: &str) -> Result<(), String> {
        if self.0.invalid {
            return Err(format!("{call}: the buffer is invalid (its creation failed)"));
        }
        if self.0.destroyed.load(Ordering::Relaxed) {
            return Err(format!("{call}: the buffer was destroyed"));
        }
        if *lock(&self.0.map) != MapState::Unmapped {
            return Err(format!("{call}: the buffer is mapped (unmap it before the GPU uses it)"));
        }
        Ok(())
    }
}

impl BufferInterface for Buffer {
    fn map_async(&self, mode: wgpu::MapMode, range: std::ops::Range<u64>, callback: BufferMapCallback) {
        let b = &self.0;
        let check = || -> Result<(), String> {
            if b.invalid {
                return Err("the buffer is invalid".into());
            }
            if b.destroyed.load(Ordering::Relaxed) {
                return Err("the buffer was destroyed".into());
            }
            let needed = match mode {
                wgpu::MapMode::Read => wgpu::BufferUsages::MAP_READ,
                wgpu::MapMode::Write => wgpu::BufferUsages::MAP_WRITE,
            };
            if !b.usage.contains(needed) {
                return Err(format!("mapping for {mode:?} needs usage {needed:?}; the buffer has {:?}", b.usage));
            }
            if !range.start.is_multiple_of(wgpu::MAP_ALIGNMENT)
                || !(range.end - range.start).is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT)
            {
                return Err(format!("range {range:?} is not aligned (offset to 8 bytes, size to 4)"));
            }
            if range.start > range.end || range.end > b.size {
                return Err(format!("range {range:?} is outside the buffer's {} bytes", b.size));
            }
            if *lock(&b.map) != MapState::Unmapped {
                return Err("the buffer is already mapped or being mapped".into());
            }
            Ok(())
        };
        match check() {
            Ok(()) => {
                *lock(&b.map) = MapState::Pending(mode, range.clone());
                let inner = b.clone();
                b.shared.defer(Box::new(move || {
                    let mut map = lock(&inner.map);
                    let result = match &*map {
                        MapState::Pending(m, r) if *m == mode && *r == range => {
                            *map = MapState::Mapped(mode, range);
                            Ok(())
                        }
                        // Unmapped or destroyed before the callback: wgpu reports an aborted map.
                        _ => Err(wgpu::BufferAsyncError),
                    };
                    drop(map);
                    callback(result);
                }));
            }
            Err(e) => {
                b.shared.errors.report(validation("Buffer::map_async", &e));
                b.shared.defer(Box::new(move || callback(Err(wgpu::BufferAsyncError))));
            }
        }
    }

    fn get_mapped_range(
        &self,
        sub_range: std::ops::Range<u64>,
    ) -> Result<DispatchBufferMappedRange, wgpu::MapRangeError> {
        let b = &self.0;
        let map = lock(&b.map).clone();
        // wgpu's own map context rejects a range that is not mapped right after this call; a range
        // of zeros that writes nothing back stands for it meanwhile (MapRangeError has no public
        // constructor for custom backends).
        let len = sub_range.end.saturating_sub(sub_range.start) as usize;
        let MapState::Mapped(mode, mapped) = map else {
            return Ok(DispatchBufferMappedRange::custom(MappedRange {
                buffer: b.clone(),
                offset: 0,
                data: vec![0; len],
                write_back: false,
            }));
        };
        if sub_range.start < mapped.start || sub_range.end > mapped.end || sub_range.start > sub_range.end {
            return Ok(DispatchBufferMappedRange::custom(MappedRange {
                buffer: b.clone(),
                offset: 0,
                data: vec![0; len],
                write_back: false,
            }));
        }
        let (start, end) = (sub_range.start as usize, sub_range.end as usize);
        let copy = b.data.read().unwrap_or_else(std::sync::PoisonError::into_inner)[start..end].to_vec();
        Ok(DispatchBufferMappedRange::custom(MappedRange {
            buffer: b.clone(),
            offset: start,
            data: copy,
            write_back: mode == wgpu::MapMode::Write,
        }))
    }

    fn unmap(&self) {
        *lock(&self.0.map) = MapState::Unmapped;
    }

    fn destroy(&self) {
        self.0.destroyed.store(true, Ordering::Relaxed);
        *lock(&self.0.map) = MapState::Unmapped;
    }
}

/// A mapped range: a copy of the bytes, written back when it is dropped if the buffer was mapped
/// for writing (so no reference into the buffer outlives the lock that guards it).
#[derive(Debug)]
pub(crate) struct MappedRange {
    buffer: Arc<BufferInner>,
    offset: usize,
    data: Vec<u8>,
    write_back: bool,
}

impl BufferMappedRangeInterface for MappedRange {
    fn len(&self) -> usize {
        self.data.len()
    }

    unsafe fn read_slice(&self) -> &[u8] {
        &self.data
    }

    unsafe fn write_slice(&mut self) -> wgpu::WriteOnly<'_, [u8]> {
        wgpu::WriteOnly::from_mut(&mut self.data[..])
    }
}

impl Drop for MappedRange {
    fn drop(&mut self) {
        if self.write_back {
            let mut data = self.buffer.data.write().unwrap_or_else(std::sync::PoisonError::into_inner);
            if let Some(dst) = data.get_mut(self.offset..self.offset + self.data.len()) {
                dst.copy_from_slice(&self.data);
            }
        }
    }
}
