//! Adapter and device selection, buffer helpers, and readback with a timeout.

use std::sync::{Arc, Mutex};
use std::time::Duration;

/// GPU errors, each naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found{0} (install a Vulkan driver, e.g. Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1)")]
    NoAdapter(String),
    #[error("POINTPATH_ADAPTER='{want}' matches none of the adapters: {have}")]
    NoMatch { want: String, have: String },
    #[error("could not open a device on adapter '{adapter}': {msg}")]
    Device { adapter: String, msg: String },
    #[error("GPU validation error in {stage}: {msg}")]
    Validation { stage: String, msg: String },
    #[error("GPU work did not finish within {0:?}")]
    Timeout(Duration),
    #[error("GPU readback failed: {0}")]
    Map(String),
}

impl From<GpuError> for crate::chain::PreprocessError {
    fn from(e: GpuError) -> Self {
        crate::chain::PreprocessError::Gpu(e.to_string())
    }
}

/// The adapter, device and queue everything runs on.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Longest time a submission may take before it is called hung.
    pub timeout: Duration,
    /// Errors the device reported outside an error scope.
    uncaptured: Arc<Mutex<Vec<String>>>,
}

fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl GpuContext {
    /// Picks an adapter: the one whose name contains `POINTPATH_ADAPTER` when set, else the best
    /// by type (discrete, integrated, virtual, other, CPU such as lavapipe); Vulkan, Metal or DX12.
    pub fn new() -> Result<GpuContext, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::PRIMARY;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
        let compute: Vec<wgpu::Adapter> = adapters
            .into_iter()
            .filter(|a| {
                a.get_downlevel_capabilities()
                    .flags
                    .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            })
            .collect();
        if compute.is_empty() {
            return Err(GpuError::NoAdapter(String::new()));
        }
        let adapter = match std::env::var("POINTPATH_ADAPTER")
            .ok()
            .filter(|s| !s.is_empty())
        {
            Some(want) => {
                let lw = want.to_lowercase();
                let have = compute
                    .iter()
                    .map(|a| a.get_info().name)
                    .collect::<Vec<_>>()
                    .join(", ");
                compute
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&lw))
                    .ok_or(GpuError::NoMatch { want, have })?
            }
            None => compute
                .into_iter()
                .min_by_key(|a| rank(a.get_info().device_type))
                .ok_or(GpuError::NoAdapter(String::new()))?,
        };
        let info = adapter.get_info();
        let mut limits = wgpu::Limits::downlevel_defaults();
        let al = adapter.limits();
        limits.max_storage_buffer_binding_size = al.max_storage_buffer_binding_size;
        limits.max_buffer_size = al.max_buffer_size;
        limits.max_compute_workgroups_per_dimension = al.max_compute_workgroups_per_dimension;
        limits.max_storage_buffers_per_shader_stage =
            al.max_storage_buffers_per_shader_stage.min(8);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("pointpath.device"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device {
            adapter: info.name.clone(),
            msg: e.to_string(),
        })?;
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let timeout = std::env::var("POINTPATH_GPU_TIMEOUT_S")
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .map(Duration::from_secs_f64)
            .unwrap_or(Duration::from_secs(20));
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
            timeout,
            uncaptured,
        })
    }

    /// A one-line description: name, type, backend, driver.
    pub fn describe(&self) -> String {
        let i = &self.info;
        format!(
            "{} ({:?}, {:?}, driver {} {})",
            i.name, i.device_type, i.backend, i.driver, i.driver_info
        )
    }

    /// Creates a compute pipeline from WGSL source, without runtime bounds checks: every shader
    /// in `shaders/` clamps its indices itself (their header comments say how), which is what
    /// makes this sound. Validation errors come back as [`GpuError::Validation`].
    pub fn compute_pipeline(
        &self,
        stage: &str,
        wgsl: &str,
        layout: &wgpu::BindGroupLayout,
        checked: bool,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        self.compute_pipeline_with(stage, wgsl, layout, checked, &[])
    }

    /// As [`GpuContext::compute_pipeline`], with values for the shader's `override` constants.
    pub fn compute_pipeline_with(
        &self,
        stage: &str,
        wgsl: &str,
        layout: &wgpu::BindGroupLayout,
        checked: bool,
        constants: &[(&str, f64)],
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some(stage),
            source: wgpu::ShaderSource::Wgsl(wgsl.into()),
        };
        let module = if checked {
            self.device.create_shader_module(desc)
        } else {
            // SAFETY: the shaders clamp every array index to the buffer extents the host sizes
            // them to (width·height elements, validated before upload), see their headers.
            unsafe {
                self.device
                    .create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked())
            }
        };
        let pl = self
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(stage),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(stage),
                layout: Some(&pl),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    ..Default::default()
                },
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation {
                stage: stage.into(),
                msg: e.to_string(),
            });
        }
        Ok(pipeline)
    }

    /// A bind-group layout of one uniform at binding 0 followed by storage buffers
    /// (`read_only[k]` for binding k + 1).
    pub fn layout(&self, stage: &str, read_only: &[bool]) -> wgpu::BindGroupLayout {
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }];
        for (k, &ro) in read_only.iter().enumerate() {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: k as u32 + 1,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: ro },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            });
        }
        self.device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(stage),
                entries: &entries,
            })
    }

    /// A bind group binding `buffers` in order from binding 0.
    pub fn bind(
        &self,
        stage: &str,
        layout: &wgpu::BindGroupLayout,
        buffers: &[&wgpu::Buffer],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(k, b)| wgpu::BindGroupEntry {
                binding: k as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(stage),
            layout,
            entries: &entries,
        })
    }

    /// A storage buffer of `size` bytes that can be copied from and to.
    pub fn storage(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16).next_multiple_of(16),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A uniform buffer holding `data`.
    pub fn uniform<T: bytemuck::Pod>(&self, label: &str, data: &T) -> wgpu::Buffer {
        let b = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (std::mem::size_of::<T>() as u64).next_multiple_of(16),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue.write_buffer(&b, 0, bytemuck::bytes_of(data));
        b
    }

    /// A buffer the CPU can map for reading.
    pub fn staging(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16).next_multiple_of(16),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Submits `cmd` and waits for it with the context's timeout.
    pub fn submit_and_wait(&self, cmd: wgpu::CommandBuffer) -> Result<(), GpuError> {
        let idx = self.queue.submit([cmd]);
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(idx),
                timeout: Some(self.timeout),
            })
            .map_err(|_| GpuError::Timeout(self.timeout))?;
        self.take_errors("submission")
    }

    /// Maps the first `len` bytes of each staging buffer, copies them into the outputs, unmaps.
    /// All maps are waited for in one poll.
    pub fn read_back(&self, jobs: &mut [(&wgpu::Buffer, &mut [u8])]) -> Result<(), GpuError> {
        let results: Arc<Mutex<Vec<Option<Result<(), String>>>>> =
            Arc::new(Mutex::new(vec![None; jobs.len()]));
        for (k, (buf, out)) in jobs.iter().enumerate() {
            let r = results.clone();
            buf.slice(0..out.len() as u64)
                .map_async(wgpu::MapMode::Read, move |res| {
                    if let Ok(mut v) = r.lock() {
                        v[k] = Some(res.map_err(|e| e.to_string()));
                    }
                });
        }
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(self.timeout),
            })
            .map_err(|_| GpuError::Timeout(self.timeout))?;
        let res = results
            .lock()
            .map_err(|_| GpuError::Map("poisoned".into()))?
            .clone();
        for (k, (buf, out)) in jobs.iter_mut().enumerate() {
            match &res[k] {
                Some(Ok(())) => {}
                Some(Err(e)) => return Err(GpuError::Map(e.clone())),
                None => return Err(GpuError::Timeout(self.timeout)),
            }
            {
                let view = buf
                    .slice(0..out.len() as u64)
                    .get_mapped_range()
                    .map_err(|e| GpuError::Map(e.to_string()))?;
                out.copy_from_slice(&view);
            }
            buf.unmap();
        }
        self.take_errors("readback")
    }

    /// Returns an error when the device reported any error since the last call.
    pub fn take_errors(&self, stage: &str) -> Result<(), GpuError> {
        let mut v = self
            .uncaptured
            .lock()
            .map_err(|_| GpuError::Map("poisoned".into()))?;
        if v.is_empty() {
            return Ok(());
        }
        let msg = v.join("; ");
        v.clear();
        Err(GpuError::Validation {
            stage: stage.into(),
            msg,
        })
    }

    /// `pointpath gpu-info`: adapter, driver and the limits that matter here.
    pub fn report(&self) -> String {
        let l = self.device.limits();
        let mut s = format!("adapter:  {}\n", self.info.name);
        s += &format!(
            "type:     {:?}\nbackend:  {:?}\ndriver:   {} ({})\n",
            self.info.device_type, self.info.backend, self.info.driver, self.info.driver_info
        );
        s += &format!(
            "limits:   max_storage_buffer_binding_size={} max_buffer_size={} max_compute_workgroups_per_dimension={} max_compute_invocations_per_workgroup={}\n",
            l.max_storage_buffer_binding_size, l.max_buffer_size, l.max_compute_workgroups_per_dimension, l.max_compute_invocations_per_workgroup
        );
        s
    }
}
