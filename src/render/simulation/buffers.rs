//! The render world's buffers: each counted in [`FireGpuMemory`](crate::FireGpuMemory) for as
//! long as it lives, and the input buffers that regrow when their inputs outgrow them.

use super::*;

/// A GPU buffer counted in [`FireGpuMemory`](crate::FireGpuMemory) for as long as it lives;
/// dropping it destroys the buffer at once rather than when wgpu gets round to it.
pub struct TrackedBuffer {
    pub(super) buffer: Buffer,
    pub(super) counter: GpuMemoryCounter,
}

impl TrackedBuffer {
    pub(super) fn new(counter: &GpuMemoryCounter, buffer: Buffer) -> Self {
        counter.add(buffer.size());
        Self {
            buffer,
            counter: counter.clone(),
        }
    }
}

impl std::ops::Deref for TrackedBuffer {
    type Target = Buffer;
    fn deref(&self) -> &Buffer {
        &self.buffer
    }
}

impl Drop for TrackedBuffer {
    fn drop(&mut self) {
        self.counter.remove(self.buffer.size());
        self.buffer.destroy();
    }
}

/// Creates the render world's buffers, all counted by one [`GpuMemoryCounter`].
pub(crate) struct Allocator<'a> {
    pub(super) device: &'a RenderDevice,
    pub(super) counter: &'a GpuMemoryCounter,
}

impl<'a> Allocator<'a> {
    pub(crate) fn new(device: &'a RenderDevice, counter: &'a GpuMemoryCounter) -> Self {
        Self { device, counter }
    }

    pub(super) fn with_data(
        &self,
        label: &'static str,
        contents: &[u8],
        usage: BufferUsages,
    ) -> TrackedBuffer {
        let buffer = self.device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        });
        TrackedBuffer::new(self.counter, buffer)
    }

    pub(crate) fn zeroed(
        &self,
        label: &'static str,
        size: u64,
        usage: BufferUsages,
    ) -> TrackedBuffer {
        let buffer = self.device.create_buffer(&BufferDescriptor {
            label: Some(label),
            // wgpu rejects empty bindings; every buffer holds at least one 16-byte element.
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        });
        TrackedBuffer::new(self.counter, buffer)
    }

    pub(super) fn storage(&self, label: &'static str, size: u64) -> TrackedBuffer {
        self.zeroed(
            label,
            size,
            BufferUsages::STORAGE | BufferUsages::COPY_SRC | BufferUsages::COPY_DST,
        )
    }

    pub(crate) fn uniform(&self, label: &'static str, contents: &[u8]) -> TrackedBuffer {
        self.with_data(
            label,
            contents,
            BufferUsages::UNIFORM | BufferUsages::COPY_DST,
        )
    }

    pub(super) fn staging(&self, label: &'static str, size: u64) -> TrackedBuffer {
        self.zeroed(label, size, BufferUsages::MAP_READ | BufferUsages::COPY_DST)
    }
}

/// A storage buffer of inputs the volume rewrites when they change (its heat boxes), replaced
/// by one of the next power of two in size when they outgrow it.
pub(super) struct InputBuffer {
    pub(super) buffer: TrackedBuffer,
    pub(super) capacity: usize,
    pub(super) label: &'static str,
    pub(super) item_size: usize,
}

impl InputBuffer {
    pub(super) fn new(alloc: &Allocator, label: &'static str, item_size: usize) -> Self {
        Self {
            buffer: alloc.storage(label, item_size as u64),
            capacity: 1,
            label,
            item_size,
        }
    }

    /// Writes `items`; true if the buffer was replaced, so its bind group must be rebuilt.
    pub(super) fn write<T: bytemuck::Pod>(
        &mut self,
        alloc: &Allocator,
        queue: &RenderQueue,
        items: &[T],
    ) -> bool {
        let regrown = items.len() > self.capacity;
        if regrown {
            self.capacity = items.len().next_power_of_two();
            self.buffer = alloc.storage(self.label, (self.capacity * self.item_size) as u64);
        }
        if !items.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(items));
        }
        regrown
    }
}
