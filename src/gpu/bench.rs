//! Timing the GPU path's frames for `skyrast bench`: render only, as a benchmark of a renderer means
//! it. Uploads and pipelines are made, and one whole frame run, before timing; each timed frame then
//! encodes every pass (shadow maps, dynamic environments, the camera's view) into the same target,
//! submits and waits for the device to finish. Nothing is read back.

use std::time::{Duration, Instant};

use super::queries::Recorder;
use super::GpuRenderer;
use crate::error::Result;
use crate::scene::Scene;

impl GpuRenderer {
    /// The time of each of `frames` renders of `scene`'s frame (see the module docs for what is
    /// timed).
    pub fn time_frames(&self, scene: &Scene, frames: usize) -> Result<Vec<Duration>> {
        let plan = scene.plan();
        self.check_supported(scene, &plan)?;
        // Warm-up: pipelines into the cache, and a frame end to end.
        self.render_frame(scene, false)?;
        self.scoped(|| {
            let uploads = self.uploads(scene)?;
            let view = &plan.views[0];
            let (w, h) = (view.width, view.height);
            let color = self.target("bench target", w, h, view.color_format().into(), wgpu::TextureUsages::COPY_SRC);
            let target = color.create_view(&Default::default());
            let mut times = Vec::with_capacity(frames);
            for _ in 0..frames {
                let start = Instant::now();
                let mut rec = Recorder::new(false);
                let mut encoder = self.encoder("bench frame");
                let res = self.resources_from(&mut encoder, scene, &plan, uploads.clone(), &mut rec)?;
                self.encode_view(&mut encoder, scene, &plan.views[0], &target, &res, &mut rec);
                let index = self.queue.submit([encoder.finish()]);
                self.device
                    .poll(wgpu::PollType::Wait { submission_index: Some(index), timeout: None })
                    .map_err(|e| super::gpu_error(format!("{}: {e}", self.adapter_name())))?;
                times.push(start.elapsed());
            }
            Ok(times)
        })
    }
}
