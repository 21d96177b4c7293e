//! Buffers (docs/DESIGN.md §13.2): bytes charged to the memory budget, mapping as wgpu-core has it
//! (`map_async` completes at the next poll), and mapped ranges: a read mapping's view reads the
//! buffer's bytes in place under its read lock; a write mapping's view is a copy written back when
//! it is dropped.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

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
    /// The bytes. A read-mapped view holds the read lock while it lives; every writer checks
    /// first that the buffer is not mapped (`Buffer::usable`), and wgpu refuses to unmap a buffer
    /// whose views are alive, so no writer ever waits on a view.
    pub data: Arc<parking_lot::RwLock<Vec<u8>>>,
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
        if mode == wgpu::MapMode::Read {
            // In place: a readback of a frame is read once, and a copy of it would cost as much
            // again (and fresh pages for every frame).
            return Ok(DispatchBufferMappedRange::custom(ReadRange {
                bytes: b.data.read_arc(),
                start,
                end,
                copy: None,
            }));
        }
        let copy = b.data.read()[start..end].to_vec();
        Ok(DispatchBufferMappedRange::custom(MappedRange {
            buffer: b.clone(),
            offset: start,
            data: copy,
            write_back: true,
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

/// A read-mapped range: the buffer's bytes `start..end` under its read lock. Writing to a
/// read mapping is not allowed (wgpu-core refuses it); should it be asked for, the writes go to a
/// copy that is dropped.
pub(crate) struct ReadRange {
    bytes: parking_lot::ArcRwLockReadGuard<parking_lot::RawRwLock, Vec<u8>>,
    start: usize,
    end: usize,
    copy: Option<Vec<u8>>,
}

impl std::fmt::Debug for ReadRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReadRange").field("start", &self.start).field("end", &self.end).finish_non_exhaustive()
    }
}

impl BufferMappedRangeInterface for ReadRange {
    fn len(&self) -> usize {
        self.end - self.start
    }

    unsafe fn read_slice(&self) -> &[u8] {
        self.copy.as_deref().unwrap_or(&self.bytes[self.start..self.end])
    }

    unsafe fn write_slice(&mut self) -> wgpu::WriteOnly<'_, [u8]> {
        let copy = self.copy.get_or_insert_with(|| self.bytes[self.start..self.end].to_vec());
        wgpu::WriteOnly::from_mut(&mut copy[..])
    }
}

/// A write-mapped range: a copy of the bytes, written back when it is dropped (so no reference
/// into the buffer outlives the lock that guards it).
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
            let mut data = self.buffer.data.write();
            if let Some(dst) = data.get_mut(self.offset..self.offset + self.data.len()) {
                dst.copy_from_slice(&self.data);
            }
        }
    }
}
