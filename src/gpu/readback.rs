//! Reading GPU buffers back to the CPU.

use super::context::{Gpu, GpuError};

/// Maps `buffer` (MAP_READ) after the queue's work and copies its bytes out.
pub fn read_buffer(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    read_buffer_after(gpu, buffer, None)
}

/// [`read_buffer`] once `submission` (the one that wrote it) is done, not the whole queue.
pub fn read_buffer_after(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    submission: Option<wgpu::SubmissionIndex>,
) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.wait_for(submission)?;
    // A buffer that a later submission also writes maps only after that one: wait for the
    // whole queue then, rather than for a callback that no poll would deliver.
    let mapped = match rx.try_recv() {
        Ok(r) => r,
        Err(_) => {
            gpu.wait()?;
            rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?
        }
    };
    mapped.map_err(|e| GpuError::Readback(e.to_string()))?;
    let data = buffer
        .get_mapped_range(..)
        .map_err(|e| GpuError::Readback(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(data)
}
