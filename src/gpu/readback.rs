//! Reading a GPU run's state back in the CPU reference's form (for
//! snapshots, checkpoints and the cross-checks).

use super::buffers::plane_bases;
use super::layout::{damage_of_words, of_damage_words, PackedContact};
use super::passes::read_buffer;
use super::stepper::GpuStepper;
use super::{unpack, Precision};
use crate::dem::State;
use crate::error::Result;
use crate::law::ContactState;

impl GpuStepper<'_> {
    /// `count` reals of `b`, stored at `storage` (`real()` or `acc()`).
    fn read_reals(&self, b: &wgpu::Buffer, count: usize, storage: Precision) -> Result<Vec<f64>> {
        let size = (count * storage.size()).max(16) as u64;
        let mut v = unpack(&read_buffer(self.gpu, b, &self.staging, size)?, storage);
        v.truncate(count);
        Ok(v)
    }

    /// `count` vec4 words of `b`, stored at `storage`.
    fn read_vec4(
        &self,
        b: &wgpu::Buffer,
        count: usize,
        storage: Precision,
    ) -> Result<Vec<[f64; 4]>> {
        let size = (count * 4 * storage.size()).max(16) as u64;
        let v = unpack(&read_buffer(self.gpu, b, &self.staging, size)?, storage);
        Ok(v.chunks_exact(4)
            .take(count)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect())
    }

    /// Every contact's damage words `(max u_n with the broken mark,
    /// max |u_s|)`.
    pub(super) fn damage_words(&self) -> Result<Vec<[f64; 2]>> {
        let m = self.model.contacts();
        let w = self.read_reals(
            &self.state_buffers.contact_damage,
            2 * m,
            self.precision.real(),
        )?;
        Ok(w.chunks_exact(2).map(|w| [w[0], w[1]]).collect())
    }

    /// Contact `c`'s D from its damage words (as the GPU derives it).
    pub(super) fn damage_of(&self, c: usize, words: [f64; 2]) -> f64 {
        damage_of_words(
            self.model.law(c),
            &self.model.geom[c],
            self.model.shear,
            words,
        )
    }

    /// The whole state, in the CPU reference's form.
    pub fn read_state(&self) -> Result<State> {
        let (x, v, w) = self.read_particles()?;
        let contacts = self.read_contacts(&x, &v)?;
        Ok(State {
            step: self.step,
            x,
            v,
            w,
            contacts,
            wall_work: self.wall_work,
            fixtures: self.fixture_state()?,
        })
    }

    /// Every particle's position, half-step velocity and angular velocity.
    #[allow(clippy::type_complexity)]
    pub(super) fn read_particles(&self) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>)> {
        let n = self.model.particles();
        let sb = &self.state_buffers;
        let r = self.precision.real();
        let x = self.read_positions()?;
        let velocity = self.read_vec4(&sb.velocity, n, r)?;
        // (v, ω_x) and (ω_y, ω_z).
        let angular_velocity: Vec<[f64; 3]> = if self.model.dynamics.rotation {
            let yz = self.read_reals(&sb.angular_velocity, 2 * n, r)?;
            velocity
                .iter()
                .zip(yz.chunks_exact(2))
                .map(|(v, w)| [v[3], w[0], w[1]])
                .collect()
        } else {
            vec![[0.0; 3]; n]
        };
        let v: Vec<[f64; 3]> = velocity.iter().map(|v| [v[0], v[1], v[2]]).collect();
        Ok((x, v, angular_velocity))
    }

    /// Every particle's position (reference plus displacement, less its
    /// compensation at f32), without the velocities: a clip gauge's read.
    pub(super) fn read_positions(&self) -> Result<Vec<[f64; 3]>> {
        let n = self.model.particles();
        let sb = &self.state_buffers;
        let (a, r) = (self.precision.acc(), self.precision.real());
        let mut displacement: Vec<[f64; 3]> = self
            .read_reals(&sb.displacement, 3 * n, a)?
            .chunks_exact(3)
            .map(|u| [u[0], u[1], u[2]])
            .collect();
        if self.precision == Precision::F32 {
            // The compensated sum is u − c.
            let c = self.read_vec4(&sb.displacement_c, n, r)?;
            for (u, c) in displacement.iter_mut().zip(&c) {
                for q in 0..3 {
                    u[q] -= c[q];
                }
            }
        }
        Ok((0..n)
            .map(|i| {
                let (x0, u) = (self.model.reference[i], displacement[i]);
                [x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]]
            })
            .collect())
    }

    /// Per contact its F_s, shear displacement and shear Kelvin vectors
    /// (`k + 2` of them), back from the contact's tangent basis (the one
    /// the upload and the contact pass use) at positions `x`, velocities `v`.
    fn read_shear_history(&self, x: &[[f64; 3]], v: &[[f64; 3]]) -> Result<Vec<[f64; 4]>> {
        let (m, k) = (self.model.contacts(), self.k);
        let bases = plane_bases(&self.model, x, v);
        let words = self.read_reals(
            &self.state_buffers.shear_history,
            m * 2 * (k + 2),
            self.precision.acc(),
        )?;
        Ok(words
            .chunks_exact(2 * (k + 2))
            .zip(&bases)
            .flat_map(|(h, [t1, t2])| {
                h.chunks_exact(2).map(|ab| {
                    let w: [f64; 3] = std::array::from_fn(|q| ab[0] * t1[q] + ab[1] * t2[q]);
                    [w[0], w[1], w[2], 0.0]
                })
            })
            .collect())
    }

    /// Every contact's state, with the particles at `x`, `v`.
    fn read_contacts(&self, x: &[[f64; 3]], v: &[[f64; 3]]) -> Result<Vec<ContactState>> {
        let m = self.model.contacts();
        let (shear, k) = (self.model.shear, self.k);
        let sb = &self.state_buffers;
        let a = self.precision.acc();
        let normal = self.read_reals(&sb.contact_normal, 2 * m, a)?;
        let damage = self.damage_words()?;
        let kelvin_normal: Vec<[f64; 4]> = if k > 0 {
            let flat = self.read_reals(&sb.kelvin_normal, m * k, a)?;
            flat.chunks_exact(k)
                .map(|u| {
                    let mut w = [0.0; 4];
                    w[..k].copy_from_slice(u);
                    w
                })
                .collect()
        } else {
            vec![[0.0; 4]; m]
        };
        let shear_history = if shear {
            self.read_shear_history(x, v)?
        } else {
            Vec::new()
        };
        Ok((0..m)
            .map(|c| {
                let f = &normal[2 * c..2 * c + 2];
                let (max_opening, max_shear, _) = of_damage_words(damage[c]);
                let d = self.damage_of(c, damage[c]);
                let mut w = PackedContact {
                    normal: [f[0], f[1], max_opening, d],
                    kelvin_normal: kelvin_normal[c],
                    shear_displacement: [0.0, 0.0, 0.0, max_shear],
                    ..Default::default()
                };
                if shear {
                    // F_s, the shear displacement, the shear Kelvin units.
                    let h = &shear_history[c * (k + 2)..(c + 1) * (k + 2)];
                    w.shear[0] = h[0];
                    w.shear[1..=k].copy_from_slice(&h[2..]);
                    w.shear_displacement[..3].copy_from_slice(&h[1][..3]);
                }
                w.state(shear, k)
            })
            .collect())
    }
}
