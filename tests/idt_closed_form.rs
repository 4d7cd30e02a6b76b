//! IDT on a linear elastic disc (issue 37): the stresses at the centre
//! against the closed form of a disc under two opposite diametral loads P
//! (thickness t, diameter D): σ_x = 2P/(π·t·D) across the loaded diameter,
//! σ_z = −6P/(π·t·D) along it. The assembly's stress is the contact
//! (Love–Weber) tensor `Σ f ⊗ l / V` over the contacts whose contact point
//! lies in a central cylinder of radius ρ = D/6 through the thickness; the
//! closed form is averaged over the same region (its full field, the two
//! Flamant loads and the uniform tension P/(π·R·t) of the disc's boundary
//! correction), so only the assembly's discreteness, the strips' width and
//! the loading's dynamics remain in the difference.

use gkdem::dem::CpuStepper;
use gkdem::scene::SceneKind;
use std::f64::consts::PI;

/// The closed-form (σ_x, σ_z, τ_xz) at (x, z) from the centre of a disc of
/// radius `r`, thickness `t`, loaded by P at (0, ±r) towards the centre
/// (plane stress; tension positive): two Flamant loads and the uniform
/// tension P/(π·r·t) that clears the boundary.
fn disc_stress(x: f64, z: f64, r: f64, t: f64, p: f64) -> [f64; 3] {
    let (a, b) = (r - z, r + z);
    let (r1, r2) = ((x * x + a * a).powi(2), (x * x + b * b).powi(2));
    let k = 2.0 * p / (PI * t);
    let sx = -k * (x * x * a / r1 + x * x * b / r2 - 0.5 / r);
    let sz = -k * (a.powi(3) / r1 + b.powi(3) / r2 - 0.5 / r);
    let txz = k * (a * a * x / r1 - b * b * x / r2);
    [sx, sz, txz]
}

/// The disc loaded through two strips of half-angle `alpha` with a
/// uniform radial pressure whose vertical resultant is P each side: the
/// strips' elements pair off diametrically, so the field is the diametral
/// one rotated by each element's angle φ and summed (`alpha` = 0: the
/// point loads).
fn strip_stress(x: f64, z: f64, r: f64, t: f64, p: f64, alpha: f64) -> [f64; 3] {
    if alpha == 0.0 {
        return disc_stress(x, z, r, t, p);
    }
    let n = 64;
    // Radial load per radian F0 with ∫ F0·cos φ dφ over [−α, α] = P.
    let f0 = p / (2.0 * alpha.sin());
    let mut out = [0.0; 3];
    for k in 0..n {
        let phi = -alpha + (k as f64 + 0.5) / n as f64 * 2.0 * alpha;
        let (s, c) = phi.sin_cos();
        // The pair's frame: y' along (sin φ, cos φ).
        let (xp, yp) = (x * c - z * s, x * s + z * c);
        let [a, b, tau] = disc_stress(xp, yp, r, t, f0 * 2.0 * alpha / n as f64);
        out[0] += a * c * c + b * s * s + 2.0 * tau * c * s;
        out[1] += a * s * s + b * c * c - 2.0 * tau * c * s;
        out[2] += (b - a) * c * s + tau * (c * c - s * s);
    }
    out
}

/// The closed form's average (σ_x, σ_z) over the disc of radius `rho` at
/// the centre.
fn region_average(rho: f64, r: f64, t: f64, p: f64, alpha: f64) -> (f64, f64) {
    let (nr, nt) = (100, 180);
    let (mut sx, mut sz, mut area) = (0.0, 0.0, 0.0);
    for i in 0..nr {
        let s = (i as f64 + 0.5) / nr as f64 * rho;
        for j in 0..nt {
            let th = (j as f64 + 0.5) / nt as f64 * 2.0 * PI;
            let [a, b, _] = strip_stress(s * th.cos(), s * th.sin(), r, t, p, alpha);
            // The polar area element's s·ds·dθ.
            sx += a * s;
            sz += b * s;
            area += s;
        }
    }
    (sx / area, sz / area)
}

#[test]
fn the_closed_form_average_is_the_centre_value_near_the_centre() {
    // The quadrature itself, on the closed form: at ρ → 0 the average is
    // the centre's 2P/(πtD) and −6P/(πtD).
    let (r, t, p) = (0.015, 0.006, 100.0);
    let d = 2.0 * r;
    let (sx, sz) = region_average(1e-5, r, t, p, 0.0);
    assert!((sx - 2.0 * p / (PI * t * d)).abs() < 1e-6 * sx.abs());
    assert!((sz + 6.0 * p / (PI * t * d)).abs() < 1e-6 * sz.abs());
    // The strips' superposition holds equilibrium: a narrow strip is the
    // point load, and the centre's shear is zero by symmetry.
    let [a, b, c] = strip_stress(0.0, 0.0, r, t, p, 1e-4);
    assert!((a - sx).abs() < 1e-6 * sx && (b - sz).abs() < 1e-6 * sz.abs() && c.abs() < 1e-9 * sx);
    // At the centre, Hondros (1959) for strips of half-angle α:
    // σ_x = (2P/(πDt))·(sin 2α/α − 1), σ_z = −(2P/(πDt))·(sin 2α/α + 1),
    // with P his arc load 2α·R·t·p, against the vertical resultant here
    // (their ratio sin α/α: 0.26 % at T 322's α).
    let alpha = (0.125f64).asin();
    let [a, b, _] = strip_stress(0.0, 0.0, r, t, p, alpha);
    let k = 2.0 * p / (PI * d * t) * alpha / alpha.sin();
    let g = (2.0 * alpha).sin() / alpha;
    assert!(
        (a / (k * (g - 1.0)) - 1.0).abs() < 1e-3,
        "σ_x {a} against Hondros {}",
        k * (g - 1.0)
    );
    assert!(
        (b / (-k * (g + 1.0)) - 1.0).abs() < 1e-3,
        "σ_z {b} against Hondros {}",
        -k * (g + 1.0)
    );
    // Off the centre the rotated pairs' shear is the rotated tensor's:
    // at a point on the horizontal diameter it vanishes by symmetry.
    let [_, _, c] = strip_stress(0.3 * r, 0.0, r, t, p, 0.2);
    assert!(c.abs() < 1e-9 * sx, "{c}");
}

#[test]
fn an_elastic_disc_between_idt_strips_carries_the_closed_form_centre_stresses() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/verify/idt_elastic.toml");
    let sc = gkdem::scene::load(&path, &[]).expect("scene");
    let SceneKind::Specimen(spec) = &sc.kind else {
        panic!("a specimen scene")
    };
    let lab = sc.lab.as_deref().expect("a lab scene").clone();
    let (_, model) = gkdem::run::specimen::prepare(&sc, spec, true).expect("specimen");
    let (d, t) = (spec.shape.as_ref().expect("a disc").diameter, spec.size[1]);
    let total =
        ((lab.end_displacement + 0.5 * lab.seating_ramp) / (sc.velocity * model.dt)).ceil() as u64;
    let mut st = CpuStepper::new(model);
    for _ in 0..total {
        st.step();
    }
    let fx = st.state().fixtures.clone();
    let p_top = -fx.force_on_specimen[lab.load_fixture][2];
    let p_bottom: f64 = (0..fx.force_on_specimen.len())
        .filter(|&k| k != lab.load_fixture)
        .map(|k| fx.force_on_specimen[k][2])
        .sum();
    assert!(p_top > 0.0 && p_bottom > 0.0, "{p_top} {p_bottom}");
    let p = 0.5 * (p_top + p_bottom);
    // Quasi-static: the two strips carry the same load.
    // Quasi-static: the two strips carry the same load (measured 4e-5).
    assert!(
        (p_top - p_bottom).abs() < 0.01 * p,
        "top {p_top} N, bottom {p_bottom} N"
    );
    let x = st.positions().to_vec();
    let out = st.contact_out();
    let m = &st.model;
    let (cx, cz) = (0.5 * d, 0.5 * d);
    let rho = d / 6.0;
    let mut sigma = [[0.0; 3]; 3];
    let mut inside = 0;
    for (c, o) in out.iter().enumerate() {
        let [i, j] = m.pair[c].map(|k| k as usize);
        let dv = [0, 1, 2].map(|k| x[j][k] - x[i][k]);
        let len = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt();
        let cp = [0, 1, 2].map(|k| x[i][k] + o.arm_i * dv[k] / len);
        if (cp[0] - cx).powi(2) + (cp[2] - cz).powi(2) >= rho * rho {
            continue;
        }
        inside += 1;
        for (row, f) in sigma.iter_mut().zip(o.force) {
            for (cell, l) in row.iter_mut().zip(dv) {
                *cell += f * l;
            }
        }
    }
    let v = PI * rho * rho * t;
    let (sxx, szz) = (sigma[0][0] / v, sigma[2][2] / v);
    let (ax, az) = region_average(rho, 0.5 * d, t, p, 0.0);
    let half_arc = (lab_strip_width(&sc) / d).asin();
    let (bx, bz) = region_average(rho, 0.5 * d, t, p, half_arc);
    let (x0, z0) = (2.0 * p / (PI * t * d), -6.0 * p / (PI * t * d));
    eprintln!(
        "P = {p:.4} N (top {p_top:.4}, bottom {p_bottom:.4}); {inside} contacts in ρ = D/6\n\
         σ_x: assembly {:.5e} Pa, closed form over the region {ax:.5e}, at the centre {x0:.5e} ({:+.2} %)\n\
         σ_z: assembly {:.5e} Pa, closed form over the region {az:.5e}, at the centre {z0:.5e} ({:+.2} %)\n\
         strips (α = {half_arc:.4} rad, uniform pressure): σ_x {bx:.5e} ({:+.2} %), σ_z {bz:.5e} ({:+.2} %)\n\
         σ_xz {:.3e}, σ_yy {:.3e}",
        sxx,
        100.0 * (sxx / ax - 1.0),
        szz,
        100.0 * (szz / az - 1.0),
        100.0 * (sxx / bx - 1.0),
        100.0 * (szz / bz - 1.0),
        sigma[0][2] / v,
        sigma[1][1] / v
    );
    // The bound, from measurement (seeds 11, 12 and 13 of this scene):
    // against the strips' closed form the assembly carries +5.3/+7.9/+2.7 %
    // in σ_x and +4.1/+6.7/+5.7 % in σ_z — a common +5 % (the field's
    // shape, σ_z/σ_x, agrees to 3 %) with a seed scatter of 2.6 % (σ_x).
    // 10 % is the common offset plus twice the scatter; the ratio's 5 %
    // holds the field's shape, which no rescaling of the section (an
    // effective diameter or thickness) can fake.
    assert!((sxx / bx - 1.0).abs() < 0.10, "σ_x {sxx} against {bx}");
    assert!((szz / bz - 1.0).abs() < 0.10, "σ_z {szz} against {bz}");
    let ratio = (szz / sxx) / (bz / bx);
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "σ_z/σ_x against the closed form's: {ratio}"
    );
    // No shear at the centre, and the free faces keep σ_y small.
    assert!((sigma[0][2] / v).abs() < 0.05 * szz.abs(), "σ_xz");
    assert!((sigma[1][1] / v).abs() < 0.05 * szz.abs(), "σ_yy");
}

/// The chord width of the scene's strips, m.
fn lab_strip_width(sc: &gkdem::scene::Scene) -> f64 {
    let doc: toml::Value =
        toml::from_str(&std::fs::read_to_string(&sc.source).expect("scene")).expect("toml");
    let w = doc["fixture"][0]["width"].as_str().expect("width");
    w.trim_end_matches(" mm").parse::<f64>().expect("mm") * 1e-3
}
