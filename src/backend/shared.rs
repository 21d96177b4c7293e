//! What a device's objects share (docs/DESIGN.md §13.2): the raster settings, the error channel, the
//! memory charged against the budget, and the callbacks waiting for `poll`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use wgpu::custom::BoxDeviceLostCallback;

use crate::backend::error::{lock, ErrorSink};
use crate::RasterConfig;

/// What a device's objects share: the raster settings, the error channel, the memory charged
/// against the budget, and the callbacks waiting for `poll`.
pub(crate) struct DeviceShared {
    pub config: RasterConfig,
    pub features: wgpu::Features,
    pub limits: wgpu::Limits,
    pub errors: ErrorSink,
    used: AtomicU64,
    pending: Mutex<Vec<Box<dyn FnOnce() + Send>>>,
    pub lost: Mutex<Option<BoxDeviceLostCallback>>,
    pub destroyed: AtomicBool,
    pub submissions: AtomicU64,
}

impl std::fmt::Debug for DeviceShared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DeviceShared").field("config", &self.config).finish_non_exhaustive()
    }
}

impl DeviceShared {
    pub(crate) fn new(config: RasterConfig, features: wgpu::Features, limits: wgpu::Limits) -> Self {
        DeviceShared {
            config,
            features,
            limits,
            errors: ErrorSink::default(),
            used: AtomicU64::new(0),
            pending: Mutex::new(Vec::new()),
            lost: Mutex::new(None),
            destroyed: AtomicBool::new(false),
            submissions: AtomicU64::new(0),
        }
    }

    /// Charges `bytes` to the memory budget (`RasterConfig::max_memory`), or says why not.
    pub(crate) fn charge(self: &Arc<Self>, bytes: u64) -> Result<Charge, String> {
        let budget = self.config.max_memory;
        let mut used = self.used.load(Ordering::Relaxed);
        loop {
            let total = used.checked_add(bytes).filter(|&t| t <= budget).ok_or_else(|| {
                format!("{bytes} bytes would exceed the memory budget of {budget} bytes ({used} in use)")
            })?;
            match self.used.compare_exchange(used, total, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => return Ok(Charge { shared: self.clone(), bytes }),
                Err(now) => used = now,
            }
        }
    }

    /// Queues a callback for the next `poll` (or submit), as wgpu-core fires map and work-done
    /// callbacks from its maintenance, never inside the call that asked.
    pub(crate) fn defer(&self, f: Box<dyn FnOnce() + Send>) {
        lock(&self.pending).push(f);
    }

    /// Runs the waiting callbacks; returns whether any ran.
    pub(crate) fn maintain(&self) -> bool {
        let callbacks = std::mem::take(&mut *lock(&self.pending));
        let ran = !callbacks.is_empty();
        for f in callbacks {
            f();
        }
        ran
    }
}

/// Memory charged to the budget, returned when the object holding it is dropped.
#[derive(Debug)]
pub(crate) struct Charge {
    shared: Arc<DeviceShared>,
    bytes: u64,
}

impl Drop for Charge {
    fn drop(&mut self) {
        self.shared.used.fetch_sub(self.bytes, Ordering::Relaxed);
    }
}

/// Allocates `n` zeroed bytes without aborting when memory is short.
pub(crate) fn try_zeroed(n: u64) -> Result<Vec<u8>, String> {
    let n = usize::try_from(n).map_err(|_| format!("{n} bytes do not fit this machine's address space"))?;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| format!("out of memory allocating {n} bytes"))?;
    v.resize(n, 0);
    Ok(v)
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

pub(crate) fn next_id() -> u64 {
    NEXT_ID.fetch_add(1, Ordering::Relaxed)
}
