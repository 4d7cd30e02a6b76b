//! Particle–fixture contacts (issue 37): rigid rollers and pins
//! (cylinders), curved loading strips and flat platens, touching the
//! specimen's particles in compression only, with Coulomb friction, never
//! glued (docs/lab.md "Fixtures").
//!
//! A fixture is a rigid body extruded along y (the specimen's thickness):
//! its section in the x–z plane and its position `at` (the cylinder's or
//! the strip's axis, a point of the platen's face). The normal spring is the
//! wall law of SPEC §7, `k_n = E_w·A/r_p`, with the sphere's cross-section
//! `A = π·r_p²` for the area (a fixture has no Laguerre face), so
//! `k_n = π·E_w·r_p`; the shear spring is `k_s = α_f·k_n`; the shear force
//! is an incremental spring on the tangential slip, capped at `μ·F_n`
//! (sliding). Both are zero while the particle does not touch.
//!
//! Scalar f64: only the particles near a fixture are evaluated (a few per
//! cent of a specimen's). The WGSL twin is `fixture.wgsl` beside this file
//! (tests/fixtures.rs holds it to this one).

use std::f64::consts::PI;

/// A fixture's section in the x–z plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FixtureShape {
    /// A cylinder along y of `radius` (a roller, a pin, a loading head):
    /// particles touch its outside.
    Cylinder {
        /// Radius, m.
        radius: f64,
    },
    /// A flat platen: particles touch its face from the side `normal`
    /// points to (a unit x–z vector); the face is unbounded.
    Plane {
        /// Outward unit normal of the face, `[x, z]`.
        normal: [f64; 2],
    },
    /// A curved loading strip: the inside of a cylinder along y of
    /// `radius`, over the arc of chord `width` centred on `facing` (a unit
    /// x–z vector from the axis to the strip's middle). IDT and IDEAL-CT
    /// strips have the specimen's radius.
    Strip {
        /// Radius of curvature, m.
        radius: f64,
        /// Chord width of the strip, m.
        width: f64,
        /// Unit x–z vector from the axis to the middle of the strip.
        facing: [f64; 2],
    },
}

/// Where a particle touches a fixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touch {
    /// Overlap δ > 0, m.
    pub overlap: f64,
    /// Unit normal from the fixture into the particle (y = 0).
    pub normal: [f64; 3],
    /// Distance from the particle's centre to the contact point, `r − δ/2`, m.
    pub arm: f64,
}

impl FixtureShape {
    /// Signed gap between the fixture at `at` (x–z) and a sphere of radius
    /// `r` centred at `c`, m (negative: overlap), with the unit normal from
    /// the fixture into the particle; `None` where the particle cannot
    /// touch this fixture (beside a strip's arc, on its axis).
    pub fn gap(&self, at: [f64; 2], c: [f64; 3], r: f64) -> Option<(f64, [f64; 3])> {
        let d = [c[0] - at[0], c[2] - at[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        match *self {
            FixtureShape::Cylinder { radius } => {
                (dist > 0.0).then(|| (dist - radius - r, [d[0] / dist, 0.0, d[1] / dist]))
            }
            FixtureShape::Plane { normal } => {
                let s = d[0] * normal[0] + d[1] * normal[1];
                Some((s - r, [normal[0], 0.0, normal[1]]))
            }
            FixtureShape::Strip {
                radius,
                width,
                facing,
            } => {
                if dist <= 0.0 {
                    return None;
                }
                // Within the arc: the angle from `facing` at most asin(w/2ρ).
                let cos_half = (1.0 - (0.5 * width / radius).powi(2)).max(0.0).sqrt();
                let cos = (d[0] * facing[0] + d[1] * facing[1]) / dist;
                (cos >= cos_half).then(|| (radius - dist - r, [-d[0] / dist, 0.0, -d[1] / dist]))
            }
        }
    }

    /// The touch of a sphere (radius `r` at `c`) on the fixture at `at`, if
    /// they overlap.
    pub fn touch(&self, at: [f64; 2], c: [f64; 3], r: f64) -> Option<Touch> {
        let (gap, normal) = self.gap(at, c, r)?;
        (gap < 0.0).then(|| Touch {
            overlap: -gap,
            normal,
            arm: r + 0.5 * gap,
        })
    }
}

/// The springs and friction of one fixture's contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixtureLaw {
    /// E_w of the normal spring `k_n = π·E_w·r_p`, Pa.
    pub modulus: f64,
    /// α_f: `k_s = α_f·k_n`.
    pub shear_ratio: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// ζ of the normal dashpot `c = 2ζ·√(m_p·k_n)` (0: elastic): the
    /// impacts of the free specimen on the fixtures are inelastic.
    pub damping_ratio: f64,
}

/// A particle as a fixture contact sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moving {
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub spin: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg (the normal dashpot's scale).
    pub mass: f64,
}

/// What one fixture contact gives in a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FixtureForce {
    /// Force on the particle, N (the fixture feels the opposite).
    pub force: [f64; 3],
    /// Torque on the particle about its centre, N·m.
    pub torque: [f64; 3],
    /// Energy dissipated by sliding in this step, J.
    pub slip_dissipation: f64,
    /// Energy dissipated by the normal dashpot in this step, J.
    pub damping_dissipation: f64,
    /// Energy stored in the two springs after the step, J.
    pub stored: f64,
}

impl FixtureLaw {
    /// Normal stiffness against a particle of radius `r`, N/m.
    pub fn normal_stiffness(&self, r: f64) -> f64 {
        PI * self.modulus * r
    }

    /// One step of a contact: `touch` (or `None`: apart), the particle `p`,
    /// the fixture's velocity `vf` (x, y, z), the step `dt`; `shear` is the
    /// contact's shear force, carried from step to step (zeroed when apart).
    pub fn step(
        &self,
        touch: Option<Touch>,
        p: &Moving,
        vf: [f64; 3],
        dt: f64,
        shear: &mut [f64; 3],
    ) -> FixtureForce {
        let (v, w, r) = (p.velocity, p.spin, p.radius);
        let Some(t) = touch else {
            *shear = [0.0; 3];
            return FixtureForce::default();
        };
        let n = t.normal;
        let k_n = self.normal_stiffness(r);
        let k_s = self.shear_ratio * k_n;
        // The particle's contact point is at −arm·n from its centre.
        let arm = [-t.arm * n[0], -t.arm * n[1], -t.arm * n[2]];
        let spin = cross(w, arm);
        let rel = [0, 1, 2].map(|k| v[k] + spin[k] - vf[k]);
        let rel_n = dot(rel, n);
        // Spring and dashpot, never pulling (compression only).
        let c_n = 2.0 * self.damping_ratio * (p.mass * k_n).sqrt();
        let f_elastic = k_n * t.overlap;
        let f_n = (f_elastic - c_n * rel_n).max(0.0);
        let dashpot = (f_n - f_elastic) * rel_n * dt;
        let slip = [0, 1, 2].map(|k| (rel[k] - rel_n * n[k]) * dt);
        // Keep the carried force in the tangent plane (the normal turns as
        // the particle rolls round a roller), at its magnitude.
        let old = project_keeping_length(*shear, n);
        let mut fs = [0, 1, 2].map(|k| old[k] - k_s * slip[k]);
        let limit = self.friction * f_n;
        // The dashpot's power, −F_d·v_n ≥ 0, dissipated.
        let damped = -dashpot;
        let trial = norm(fs);
        let mut slip_dissipation = 0.0;
        if trial > limit {
            let scale = if trial > 0.0 { limit / trial } else { 0.0 };
            fs = fs.map(|x| x * scale);
            // The spring's excess slid away: F·Δu_slip, Δu_slip = (|F_trial| − μF_n)/k_s.
            if k_s > 0.0 {
                slip_dissipation = limit * (trial - limit) / k_s;
            }
        }
        *shear = fs;
        let force = [0, 1, 2].map(|k| f_n * n[k] + fs[k]);
        let shear_energy = if k_s > 0.0 {
            dot(fs, fs) / (2.0 * k_s)
        } else {
            0.0
        };
        FixtureForce {
            force,
            torque: cross(arm, fs),
            slip_dissipation,
            damping_dissipation: damped.max(0.0),
            stored: 0.5 * k_n * t.overlap * t.overlap + shear_energy,
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `v` less its component along the unit `n`, scaled back to `|v|`.
fn project_keeping_length(v: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let len = norm(v);
    if len == 0.0 {
        return v;
    }
    let vn = dot(v, n);
    let t = [0, 1, 2].map(|k| v[k] - vn * n[k]);
    let lt = norm(t);
    if lt == 0.0 {
        [0.0; 3]
    } else {
        t.map(|x| x * len / lt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: FixtureLaw = FixtureLaw {
        modulus: 1e9,
        shear_ratio: 0.5,
        friction: 0.4,
        damping_ratio: 0.0,
    };
    const R: f64 = 1e-3;

    fn moving(velocity: [f64; 3], spin: [f64; 3]) -> Moving {
        Moving {
            velocity,
            spin,
            radius: R,
            mass: 1e-5,
        }
    }

    fn still() -> Moving {
        moving([0.0; 3], [0.0; 3])
    }

    #[test]
    fn a_sphere_on_a_roller_is_pushed_out_along_the_line_of_centres() {
        let roller = FixtureShape::Cylinder { radius: 5e-3 };
        // Centre 3-4-5 away from the axis, 5.999 mm: 1 µm overlap.
        let d = 5e-3 + R - 1e-6;
        let c = [0.6 * d, 0.3, 0.8 * d];
        let t = roller.touch([0.0, 0.0], c, R).expect("touches");
        assert!((t.overlap - 1e-6).abs() < 1e-15);
        assert!((t.normal[0] - 0.6).abs() < 1e-12 && (t.normal[2] - 0.8).abs() < 1e-12);
        let mut shear = [0.0; 3];
        let f = LAW.step(Some(t), &still(), [0.0; 3], 1e-7, &mut shear);
        let k_n = PI * 1e9 * R;
        for (k, n) in [(0, 0.6), (2, 0.8)] {
            assert!((f.force[k] - k_n * 1e-6 * n).abs() < 1e-9 * k_n * 1e-6);
        }
        assert_eq!(f.force[1], 0.0);
        assert!((f.stored - 0.5 * k_n * 1e-12).abs() < 1e-12 * f.stored);
        // Apart: nothing, and the shear history is dropped.
        assert!(roller.touch([0.0, 0.0], [0.0, 0.0, 6.01e-3], R).is_none());
    }

    #[test]
    fn a_platen_pushes_along_its_normal_and_never_pulls() {
        let platen = FixtureShape::Plane {
            normal: [0.0, -1.0],
        };
        // The face at z = 10 mm facing down; a sphere below it.
        let at = [0.0, 10e-3];
        let touch = platen
            .touch(at, [3e-3, 0.0, 10e-3 - R + 2e-6], R)
            .expect("touches");
        assert!((touch.overlap - 2e-6).abs() < 1e-15);
        assert_eq!(touch.normal, [0.0, 0.0, -1.0]);
        assert!(platen.touch(at, [3e-3, 0.0, 10e-3 - R - 1e-9], R).is_none());
        let mut shear = [1.0, 0.0, 0.0];
        let f = LAW.step(None, &still(), [0.0; 3], 1e-7, &mut shear);
        assert_eq!(f.force, [0.0; 3]);
        assert_eq!(shear, [0.0; 3]);
    }

    #[test]
    fn a_strip_holds_the_particles_inside_its_arc_only() {
        // A 19.05 mm strip of radius 75 mm facing up, axis at the origin.
        let strip = FixtureShape::Strip {
            radius: 75e-3,
            width: 19.05e-3,
            facing: [0.0, 1.0],
        };
        let inside = [0.0, 0.0, 75e-3 - R + 1e-6];
        let t = strip.touch([0.0, 0.0], inside, R).expect("touches");
        assert!((t.overlap - 1e-6).abs() < 1e-15);
        assert!(
            (t.normal[2] + 1.0).abs() < 1e-15,
            "pushes down, into the disc"
        );
        // Beyond the arc's half-width (9.5 mm of chord): no contact, at any depth.
        let beside = [12e-3, 0.0, (75e-3f64.powi(2) - 12e-3f64.powi(2)).sqrt()];
        assert!(strip.gap([0.0, 0.0], beside, R).is_none());
    }

    #[test]
    fn friction_is_a_spring_up_to_mu_fn_then_slides() {
        let platen = FixtureShape::Plane { normal: [0.0, 1.0] };
        let touch = platen.touch([0.0, 0.0], [0.0, 0.0, R - 1e-6], R);
        let k_n = LAW.normal_stiffness(R);
        let (k_s, f_n) = (0.5 * k_n, k_n * 1e-6);
        let dt = 1e-6;
        let v = [1e-3, 0.0, 0.0]; // 1 nm of slip a step
        let mut shear = [0.0; 3];
        let mut dissipated = 0.0;
        for step in 1..=2000 {
            let f = LAW.step(touch, &moving(v, [0.0; 3]), [0.0; 3], dt, &mut shear);
            let elastic = k_s * 1e-9 * step as f64;
            let expect = elastic.min(0.4 * f_n);
            assert!(
                (f.force[0] + expect).abs() < 1e-9 * f_n,
                "step {step}: {} vs −{expect}",
                f.force[0]
            );
            assert!((f.force[2] - f_n).abs() < 1e-12 * f_n);
            dissipated += f.slip_dissipation;
        }
        // Once sliding, each step's slip of 1 nm dissipates μF_n·1 nm.
        let slide_steps = 2000.0 - 0.4 * f_n / (k_s * 1e-9);
        let expect = 0.4 * f_n * 1e-9 * slide_steps;
        assert!(
            (dissipated - expect).abs() < 1e-3 * expect,
            "{dissipated} vs {expect}"
        );
    }

    #[test]
    fn rolling_without_slip_on_a_platen_loads_no_shear() {
        let platen = FixtureShape::Plane { normal: [0.0, 1.0] };
        let touch = platen
            .touch([0.0, 0.0], [0.0, 0.0, R - 1e-6], R)
            .expect("touches");
        // v_x = ω_y · arm: the contact point at rest.
        let w = [0.0, 1.0, 0.0];
        let v = [touch.arm, 0.0, 0.0];
        let mut shear = [0.0; 3];
        let f = LAW.step(Some(touch), &moving(v, w), [0.0; 3], 1e-6, &mut shear);
        assert!(f.force[0].abs() < 1e-20, "{:?}", f.force);
        // A platen moving with the particle: no slip either.
        let along = moving([2.0, 0.0, 0.0], [0.0; 3]);
        let f = LAW.step(Some(touch), &along, [2.0, 0.0, 0.0], 1e-6, &mut shear);
        assert!(f.force[0].abs() < 1e-20);
    }
}
