//! The GPU stepper: the CPU reference's step (dem::cpu) as four compute
//! passes per step — contacts, walls, particles, clock — many steps per
//! submit, read back only at sample steps through reused staging buffers.

use wgpu::util::DeviceExt as _;

use super::layout::{law_table, Params};
use super::{pack, shader_source, unpack, Gpu, Precision};
use crate::dem::{Model, State, WallForces};
use crate::error::{Error, Result};
use crate::law::{ContactState, MAX_KELVIN};

/// Workgroup size of the contact and particle passes.
pub const WORKGROUP: u32 = 64;

/// Steps per submit at most (the wall-force ring's length).
pub const MAX_STEPS_PER_SUBMIT: u32 = 2048;

/// Build a compute pipeline of `entry` specialised by `constants`.
pub fn pipeline(
    gpu: &Gpu,
    precision: Precision,
    entry: &str,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline> {
    let src = shader_source(precision, entry);
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(entry),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
    let p = gpu
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Run(format!("GPU shader {entry}.wgsl: {e}")));
    }
    Ok(p)
}

/// A storage buffer with `bytes` (at least 16 bytes: unused bindings get a
/// stub, so a scene allocates only what it needs).
pub fn storage(gpu: &Gpu, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    let mut b = bytes.to_vec();
    if b.len() < 16 {
        b.resize(16, 0);
    }
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &b,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
}

/// Read a buffer back (blocking) through `staging`, which must be large enough.
pub fn read_buffer(
    gpu: &Gpu,
    src: &wgpu::Buffer,
    staging: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>> {
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    enc.copy_buffer_to_buffer(src, 0, staging, 0, size);
    gpu.queue.submit([enc.finish()]);
    let slice = staging.slice(0..size);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Run(format!("GPU poll: {e}")))?;
    rx.recv()
        .map_err(|e| Error::Run(format!("GPU readback: {e}")))?
        .map_err(|e| Error::Run(format!("GPU readback: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| Error::Run(format!("GPU readback: {e}")))?
        .to_vec();
    staging.unmap();
    Ok(data)
}

fn bind(
    gpu: &Gpu,
    p: &wgpu::ComputePipeline,
    label: &str,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let layout = p.get_bind_group_layout(0);
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &layout,
        entries: &entries,
    })
}

/// The GPU stepper of one model.
pub struct GpuStepper<'g> {
    gpu: &'g Gpu,
    /// The fixed model (host copy).
    pub model: Model,
    /// State precision.
    pub precision: Precision,
    /// Kelvin units the passes loop over (the largest of the laws).
    pub k: usize,
    shear: bool,
    rotation: bool,
    step: u64,
    wall_work: f64,
    passes: [(wgpu::ComputePipeline, wgpu::BindGroup, u32); 4],
    disp: wgpu::Buffer,
    vel: wgpu::Buffer,
    omega: wgpu::Buffer,
    hist_n: wgpu::Buffer,
    hist_s: wgpu::Buffer,
    aux: wgpu::Buffer,
    sdisp: wgpu::Buffer,
    wall_hist: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// The state as last read back, while no step has run since.
    cache: Option<State>,
}

impl<'g> GpuStepper<'g> {
    /// Upload `model` with its starting `state` (from the CPU reference's
    /// constructor, so both start from the same bits).
    pub fn new(gpu: &'g Gpu, model: Model, state: &State, precision: Precision) -> Result<Self> {
        if precision == Precision::F64 && !gpu.has_f64 {
            return Err(Error::Usage(format!(
                "--precision f64: {} has no SHADER_F64",
                gpu.info.name
            )));
        }
        let n = model.particles();
        let m = model.contacts();
        let k = model
            .laws
            .iter()
            .flatten()
            .map(|l| l.gk.n_kelvin)
            .max()
            .unwrap_or(0);
        let shear = model.shear;
        let rotation = model.dynamics.rotation;
        let damping = model.dynamics.damping > 0.0;
        let p = precision;
        let vec4s = |f: &dyn Fn(usize) -> [f64; 4], count: usize| -> Vec<u8> {
            let mut v = Vec::with_capacity(count * 4);
            for i in 0..count {
                v.extend_from_slice(&f(i));
            }
            pack(&v, p)
        };
        // Static data.
        let laws = storage(gpu, "laws", &pack(&law_table(&model.laws), p));
        let pair: Vec<u32> = (0..m)
            .flat_map(|c| {
                [
                    model.pair[c][0],
                    model.pair[c][1],
                    u32::from(model.law_of[c]),
                    0,
                ]
            })
            .collect();
        let pair = storage(gpu, "pair", bytemuck::cast_slice(&pair));
        let geom = storage(
            gpu,
            "geom",
            &vec4s(
                &|c| {
                    [
                        model.geom[c].scale,
                        model.geom[c].area,
                        model.geom[c].inv_scale,
                        0.0,
                    ]
                },
                m,
            ),
        );
        let d0 = storage(
            gpu,
            "d0",
            &vec4s(
                &|c| {
                    let [i, j] = model.pair[c];
                    let (a, b) = (model.reference[i as usize], model.reference[j as usize]);
                    [b[0] - a[0], b[1] - a[1], b[2] - a[2], 0.0]
                },
                m,
            ),
        );
        let x0r = storage(
            gpu,
            "x0r",
            &vec4s(
                &|i| {
                    let x = model.reference[i];
                    [x[0], x[1], x[2], model.radius[i]]
                },
                n,
            ),
        );
        let body = storage(
            gpu,
            "body",
            &vec4s(
                &|i| {
                    [
                        model.inv_mass[i],
                        model.inv_inertia[i],
                        model.k_bottom[i],
                        model.k_top[i],
                    ]
                },
                n,
            ),
        );
        let csr_start = storage(gpu, "csr_start", bytemuck::cast_slice(&model.csr_start));
        let csr = storage(gpu, "csr", bytemuck::cast_slice(&model.csr));
        let top = storage(gpu, "top", bytemuck::cast_slice(&model.top_particles));
        let bottom = storage(gpu, "bottom", bytemuck::cast_slice(&model.bottom_particles));
        // State.
        let disp = storage(
            gpu,
            "disp",
            &vec4s(
                &|i| {
                    let (x, x0) = (state.x[i], model.reference[i]);
                    [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2], 0.0]
                },
                n,
            ),
        );
        let vel = storage(
            gpu,
            "vel",
            &vec4s(
                &|i| {
                    let v = state.v[i];
                    [v[0], v[1], v[2], 0.0]
                },
                n,
            ),
        );
        let omega = if rotation {
            storage(
                gpu,
                "omega",
                &vec4s(
                    &|i| {
                        let w = state.w[i];
                        [w[0], w[1], w[2], 0.0]
                    },
                    n,
                ),
            )
        } else {
            storage(gpu, "omega", &[])
        };
        let cs = &state.contacts;
        let aux = storage(
            gpu,
            "aux",
            &vec4s(
                &|c| {
                    [
                        cs[c].normal.force[0],
                        cs[c].opening,
                        cs[c].max_opening,
                        cs[c].damage,
                    ]
                },
                m,
            ),
        );
        let hist_n = if k > 0 {
            storage(
                gpu,
                "hist_n",
                &vec4s(
                    &|c| {
                        let h = &cs[c].normal.kelvin;
                        [h[0][0], h[1][0], h[2][0], h[3][0]]
                    },
                    m,
                ),
            )
        } else {
            storage(gpu, "hist_n", &[])
        };
        let (hist_s, sdisp) = if shear {
            let mut hs = Vec::with_capacity(m * (k + 1) * 4);
            for c in cs.iter() {
                let f = c.shear.force;
                hs.extend_from_slice(&[f[0], f[1], f[2], 0.0]);
                for i in 0..k {
                    let u = c.shear.kelvin[i];
                    hs.extend_from_slice(&[u[0], u[1], u[2], 0.0]);
                }
            }
            (
                storage(gpu, "hist_s", &pack(&hs, p)),
                storage(
                    gpu,
                    "sdisp",
                    &vec4s(
                        &|c| {
                            let s = cs[c].shear_displacement;
                            [s[0], s[1], s[2], cs[c].max_shear]
                        },
                        m,
                    ),
                ),
            )
        } else {
            (storage(gpu, "hist_s", &[]), storage(gpu, "sdisp", &[]))
        };
        let out_len = m * 4 * p.size();
        let fo = storage(gpu, "fo", &vec![0u8; out_len]);
        let nf = if rotation {
            storage(gpu, "nf", &vec![0u8; out_len])
        } else {
            storage(gpu, "nf", &[])
        };
        let hist_len = MAX_STEPS_PER_SUBMIT;
        let wall_hist = storage(
            gpu,
            "wall_hist",
            &vec![0u8; hist_len as usize * 2 * p.size()],
        );
        let clock_init = u32::try_from(state.step)
            .map_err(|_| Error::Run("GPU clock: more than 2^32 steps".into()))?;
        let clock = storage(gpu, "clock", bytemuck::cast_slice(&[clock_init, 0, 0, 0]));
        let params = Params {
            dt: model.dt,
            damping: model.dynamics.damping,
            velocity: model.velocity,
            n_contacts: m as u32,
            n_particles: n as u32,
            n_top: model.top_particles.len() as u32,
            n_bottom: model.bottom_particles.len() as u32,
            hist_len,
        };
        let params = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("params"),
                contents: &params.bytes(p),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        let constants = [
            ("K", k as f64),
            ("SHEAR", b(shear)),
            ("ROTATION", b(rotation)),
            ("DAMPING", b(damping)),
            ("WG", f64::from(WORKGROUP)),
        ];
        let pc = pipeline(gpu, p, "contact", &constants)?;
        let pp = pipeline(gpu, p, "particle", &constants)?;
        let pw = pipeline(gpu, p, "wall", &constants)?;
        let pt = pipeline(gpu, p, "tick", &constants)?;
        let bc = bind(
            gpu,
            &pc,
            "contact",
            &[
                &params, &laws, &pair, &geom, &d0, &x0r, &disp, &vel, &omega, &hist_n, &hist_s,
                &aux, &sdisp, &fo, &nf,
            ],
        );
        let bp = bind(
            gpu,
            &pp,
            "particle",
            &[
                &params, &clock, &csr_start, &csr, &fo, &nf, &body, &disp, &vel, &omega,
            ],
        );
        let bw = bind(
            gpu,
            &pw,
            "wall",
            &[&params, &clock, &top, &bottom, &body, &disp, &wall_hist],
        );
        let bt = bind(gpu, &pt, "tick", &[&clock]);
        let groups = |count: usize| (count as u32).div_ceil(WORKGROUP).max(1);
        let largest = [
            m * (k + 1) * 4 * p.size(),
            n * 4 * p.size(),
            m * 4 * p.size(),
            hist_len as usize * 2 * p.size(),
        ]
        .into_iter()
        .max()
        .unwrap_or(16)
        .max(16);
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: largest as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            gpu,
            precision: p,
            k,
            shear,
            rotation,
            step: state.step,
            wall_work: state.wall_work,
            passes: [
                (pc, bc, groups(m)),
                (pw, bw, 1),
                (pp, bp, groups(n)),
                (pt, bt, 1),
            ],
            disp,
            vel,
            omega,
            hist_n,
            hist_s,
            aux,
            sdisp,
            wall_hist,
            staging,
            model,
            cache: None,
        })
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Advance `steps` steps; the wall forces at the start of each step.
    pub fn advance(&mut self, steps: u64) -> Result<Vec<WallForces>> {
        self.cache = None;
        let mut forces = Vec::with_capacity(steps as usize);
        let mut left = steps;
        while left > 0 {
            let k = left.min(u64::from(MAX_STEPS_PER_SUBMIT));
            let mut enc = self
                .gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("steps"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("steps"),
                    timestamp_writes: None,
                });
                for _ in 0..k {
                    for (p, b, g) in &self.passes {
                        pass.set_pipeline(p);
                        pass.set_bind_group(0, b, &[]);
                        pass.dispatch_workgroups(*g, 1, 1);
                    }
                }
            }
            self.gpu.queue.submit([enc.finish()]);
            let size = (MAX_STEPS_PER_SUBMIT as usize * 2 * self.precision.size()) as u64;
            let ring = unpack(
                &read_buffer(self.gpu, &self.wall_hist, &self.staging, size)?,
                self.precision,
            );
            let len = u64::from(MAX_STEPS_PER_SUBMIT);
            for s in self.step..self.step + k {
                let at = (s % len) as usize;
                let f = WallForces {
                    top: ring[2 * at],
                    bottom: ring[2 * at + 1],
                };
                self.wall_work += f.top * self.model.velocity * self.model.dt;
                forces.push(f);
            }
            self.step += k;
            left -= k;
        }
        Ok(forces)
    }

    fn read_vec4(&self, b: &wgpu::Buffer, count: usize) -> Result<Vec<[f64; 4]>> {
        let size = (count * 4 * self.precision.size()).max(16) as u64;
        let v = unpack(
            &read_buffer(self.gpu, b, &self.staging, size)?,
            self.precision,
        );
        Ok(v.chunks_exact(4)
            .take(count)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect())
    }

    /// The damage of every contact (sample steps).
    pub fn read_damage(&self) -> Result<Vec<f64>> {
        Ok(self
            .read_vec4(&self.aux, self.model.contacts())?
            .iter()
            .map(|a| a[3])
            .collect())
    }

    /// The whole state, in the CPU reference's form.
    #[allow(clippy::needless_range_loop)]
    pub fn read_state(&self) -> Result<State> {
        let n = self.model.particles();
        let m = self.model.contacts();
        let disp = self.read_vec4(&self.disp, n)?;
        let vel = self.read_vec4(&self.vel, n)?;
        let omega = if self.rotation {
            self.read_vec4(&self.omega, n)?
        } else {
            vec![[0.0; 4]; n]
        };
        let aux = self.read_vec4(&self.aux, m)?;
        let hist_n = if self.k > 0 {
            self.read_vec4(&self.hist_n, m)?
        } else {
            vec![[0.0; 4]; m]
        };
        let (hist_s, sdisp) = if self.shear {
            (
                self.read_vec4(&self.hist_s, m * (self.k + 1))?,
                self.read_vec4(&self.sdisp, m)?,
            )
        } else {
            (Vec::new(), vec![[0.0; 4]; m])
        };
        let x = (0..n)
            .map(|i| {
                let x0 = self.model.reference[i];
                [x0[0] + disp[i][0], x0[1] + disp[i][1], x0[2] + disp[i][2]]
            })
            .collect();
        let contacts = (0..m)
            .map(|c| {
                let mut s = ContactState::default();
                s.normal.force[0] = aux[c][0];
                s.opening = aux[c][1];
                s.max_opening = aux[c][2];
                s.damage = aux[c][3];
                s.broken = aux[c][3] >= 1.0;
                for i in 0..MAX_KELVIN.min(4) {
                    s.normal.kelvin[i][0] = hist_n[c][i];
                }
                if self.shear {
                    let base = c * (self.k + 1);
                    s.shear.force = [hist_s[base][0], hist_s[base][1], hist_s[base][2]];
                    for i in 0..self.k {
                        let h = hist_s[base + 1 + i];
                        s.shear.kelvin[i] = [h[0], h[1], h[2]];
                    }
                    s.shear_displacement = [sdisp[c][0], sdisp[c][1], sdisp[c][2]];
                    s.max_shear = sdisp[c][3];
                }
                s
            })
            .collect();
        Ok(State {
            step: self.step,
            x,
            v: vel.iter().map(|v| [v[0], v[1], v[2]]).collect(),
            w: omega.iter().map(|w| [w[0], w[1], w[2]]).collect(),
            contacts,
            wall_work: self.wall_work,
        })
    }
}

impl crate::dem::Stepper for GpuStepper<'_> {
    fn model(&self) -> &Model {
        &self.model
    }
    fn steps_done(&self) -> u64 {
        self.step
    }
    fn advance(&mut self, steps: u64, forces: &mut Vec<WallForces>) -> Result<()> {
        forces.clear();
        forces.extend(GpuStepper::advance(self, steps)?);
        Ok(())
    }
    fn parts(&mut self) -> Result<(&Model, &State)> {
        if self.cache.is_none() {
            self.cache = Some(self.read_state()?);
        }
        match &self.cache {
            Some(c) => Ok((&self.model, c)),
            None => unreachable!("filled above"),
        }
    }
    fn backend(&self) -> &'static str {
        "gpu"
    }
    fn precision(&self) -> &'static str {
        self.precision.name()
    }
    fn adapter(&self) -> String {
        self.gpu.describe()
    }
}
