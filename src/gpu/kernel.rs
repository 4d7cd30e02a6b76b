//! One contact-law step on the GPU for given states and increments
//! (`shaders/law_test.wgsl`), for the GPU-vs-CPU kernel tests.

use super::layout::{law_table, PackedContact, PACKED_CONTACT_WORDS};
use super::passes::{pipeline, read_buffer, storage};
use super::{pack, unpack, Gpu, Precision};
use crate::error::Result;
use crate::law::{ContactGeometry, ContactIncrement, ContactLaw, ContactState};

/// One kernel case: law index into the table, geometry, state, increment.
#[derive(Clone, Copy, Debug)]
pub struct LawCase {
    /// Index into the law table.
    pub law: usize,
    /// Contact geometry.
    pub geom: ContactGeometry,
    /// State before the step.
    pub state: ContactState,
    /// This step's increments.
    pub inc: ContactIncrement,
}

/// Step every case once on the GPU; the states after the step. `laws` may
/// mix shear and no shear; K is the largest Kelvin count.
pub fn step_laws(
    gpu: &Gpu,
    precision: Precision,
    laws: &[ContactLaw],
    cases: &[LawCase],
) -> Result<Vec<ContactState>> {
    let table: Vec<Option<ContactLaw>> = laws.iter().copied().map(Some).collect();
    let k = laws.iter().map(|l| l.gk.n_kelvin).max().unwrap_or(0);
    let shear = laws.iter().any(|l| l.has_shear());
    let mut input = Vec::with_capacity(cases.len() * 8);
    let mut words = Vec::with_capacity(cases.len() * PACKED_CONTACT_WORDS * 4);
    for c in cases {
        input.extend_from_slice(&[c.geom.scale, c.geom.area, c.geom.inv_scale, c.law as f64]);
        input.extend_from_slice(&[c.inc.normal, c.inc.shear[0], c.inc.shear[1], c.inc.shear[2]]);
        // law_test.wgsl's `cases: array<PackedContact>`.
        words.extend_from_slice(bytemuck::cast_slice::<_, f64>(&[PackedContact::of(
            &c.state,
        )]));
    }
    let b = |v: bool| if v { 1.0 } else { 0.0 };
    let p = pipeline(
        gpu,
        precision,
        "law_test",
        &[("K", k as f64), ("SHEAR", b(shear))],
    )?;
    let laws_buf = storage(gpu, "laws", &pack(&law_table(&table), precision));
    let input_buf = storage(gpu, "input", &pack(&input, precision));
    let case_bytes = pack(&words, precision);
    let cases_buf = storage(gpu, "cases", &case_bytes);
    let layout = p.get_bind_group_layout(0);
    let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("law_test"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: laws_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: input_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: cases_buf.as_entire_binding(),
            },
        ],
    });
    let mut enc = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("law_test"),
        });
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("law_test"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&p);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64).max(1), 1, 1);
    }
    gpu.queue.submit([enc.finish()]);
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("law_test staging"),
        size: case_bytes.len().max(16) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let out = unpack(
        &read_buffer(gpu, &cases_buf, &staging, case_bytes.len() as u64)?,
        precision,
    );
    Ok(out
        .chunks_exact(PACKED_CONTACT_WORDS * 4)
        .map(|w| {
            bytemuck::pod_read_unaligned::<PackedContact>(bytemuck::cast_slice(w)).state(true, 4)
        })
        .collect())
}
