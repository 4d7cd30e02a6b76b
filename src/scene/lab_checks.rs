//! `[test]` and `[[fixture]]` checked against the shaped specimen they
//! load: every fixture must touch it, exactly one must move, each kind has
//! the sizes it needs; refused before any allocation, naming the key.

use super::context::Ctx;
use super::lab::{FixtureSpec, LabSetup, LabTest};
use super::model::SceneKind;
use super::ranges;
use super::raw::{RawFixture, RawFixtureKind, RawMotion, RawTest};
use super::shape::Shape;
use super::SpecimenSpec;
use crate::error::Result;
use crate::law::fixture::FixtureShape;

/// Default Coulomb friction of a fixture. The virtual specimen has no
/// weight and a surface of spheres: on μ = 0.1 rollers the tiny SCB slid
/// sideways off them at the head's speed for 0.25 mm of its 0.6 mm before
/// it carried load; at μ = 0.5 the load rose from the first step with the
/// supports' reaction within 0.1 % of it (docs/lab.md, "Seating").
pub const DEFAULT_FIXTURE_FRICTION: f64 = 0.5;

/// Default ζ of a fixture contact's normal dashpot: none, the wall law's
/// elastic spring (ζ = 0.5 did not change the sliding above; measured).
pub const DEFAULT_FIXTURE_DAMPING: f64 = 0.0;

/// The load fixture's speed ramps up over this fraction of the end
/// displacement unless `test.seating_ramp` says otherwise.
pub const DEFAULT_SEATING_RAMP: f64 = 0.1;

/// Grid (per side) of the shape's points on which a fixture's gap is judged.
const GAP_GRID: usize = 200;

/// The lab set-up of a shaped specimen (`None` for the tension test).
pub(super) fn lab(
    cx: &Ctx,
    test: Option<RawTest>,
    fixtures: Vec<RawFixture>,
    kind: &SceneKind,
) -> Result<Option<Box<LabSetup>>> {
    let shaped = match kind {
        SceneKind::Specimen(s) => s.shape.as_deref().map(|sh| (sh, s)),
        SceneKind::TwoParticle(_) => None,
    };
    let Some((shape, spec)) = shaped else {
        if test.is_some() {
            return Err(cx.err(
                "test",
                "a lab test needs a shaped specimen (specimen.shape = \"disc\" or \"half_disc\")",
            ));
        }
        if !fixtures.is_empty() {
            return Err(cx.err(
                "fixture",
                "fixtures load a shaped specimen (specimen.shape = \"disc\" or \"half_disc\")",
            ));
        }
        return Ok(None);
    };
    let Some(test) = test else {
        return Err(cx.err(
            "test",
            format!(
                "missing: a {} is a lab specimen: give [test] (kind, end_displacement) and its [[fixture]]s",
                shape.outline.name()
            ),
        ));
    };
    if fixtures.is_empty() {
        return Err(cx.err(
            "fixture",
            "missing: a lab test needs its [[fixture]]s (supports and a load fixture)",
        ));
    }
    let thickness = spec.size[1];
    let (specs, load_fixture) = all_fixtures(cx, &fixtures, shape, spec.mastic_diameter[1])?;
    let end_displacement = cx.positive("test.end_displacement", test.end_displacement.si)?;
    if end_displacement > 0.5 * shape.diameter {
        return Err(cx.err(
            "test.end_displacement",
            format!(
                "{:.2} mm is more than half the diameter ({:.2} mm)",
                end_displacement * 1e3,
                0.5 * shape.diameter * 1e3
            ),
        ));
    }
    let cutoff_load = match test.cutoff_load {
        Some(q) => cx.positive("test.cutoff_load", q.si)?,
        None => crate::lab::indices::cutoff_for(thickness, test.kind.standard_thickness()),
    };
    let (notch_depth, width_w) = formula_sizes(cx, &test, shape)?;
    let seating_ramp = match test.seating_ramp {
        Some(q) => cx.non_negative("test.seating_ramp", q.si)?,
        None => DEFAULT_SEATING_RAMP * end_displacement,
    };
    if seating_ramp >= end_displacement {
        return Err(cx.err(
            "test.seating_ramp",
            format!(
                "{:.3} mm is not shorter than test.end_displacement ({:.3} mm)",
                seating_ramp * 1e3,
                end_displacement * 1e3
            ),
        ));
    }
    let gauge = gauge_points(cx, &test, spec)?;
    Ok(Some(Box::new(LabSetup {
        test: test.kind,
        end_displacement,
        cutoff_load,
        notch_depth,
        width_w,
        fixtures: specs,
        load_fixture,
        seating_ramp,
        gauge,
    })))
}

/// `test.gauge`, checked: both points inside the specimen's bounding box,
/// x1 < x2; required for DCT (its G_f is the area under load–CMOD).
fn gauge_points(cx: &Ctx, test: &RawTest, spec: &SpecimenSpec) -> Result<Option<[[f64; 2]; 2]>> {
    let Some(g) = &test.gauge else {
        if test.kind == LabTest::Dct {
            return Err(cx.err(
                "test.gauge",
                "missing: D7313's G_f is the area under load against CMOD; give the clip gauge's points, gauge = { x = [x1, x2], z = z }",
            ));
        }
        return Ok(None);
    };
    let [w, _, h] = spec.size;
    let (x1, x2, z) = (g.x[0].si, g.x[1].si, g.z.si);
    for (key, v, hi) in [
        ("test.gauge.x", x1, w),
        ("test.gauge.x", x2, w),
        ("test.gauge.z", z, h),
    ] {
        if !(0.0..=hi).contains(&v) {
            return Err(cx.err(
                key,
                format!(
                    "{:.3} mm is outside the specimen's bounding box (0 to {:.3} mm)",
                    v * 1e3,
                    hi * 1e3
                ),
            ));
        }
    }
    if x1 >= x2 {
        return Err(cx.err(
            "test.gauge.x",
            format!(
                "[{:.3}, {:.3}] mm: x1 must be less than x2",
                x1 * 1e3,
                x2 * 1e3
            ),
        ));
    }
    Ok(Some([[x1, z], [x2, z]]))
}

/// Every fixture checked, and which one is the load.
fn all_fixtures(
    cx: &Ctx,
    fixtures: &[RawFixture],
    shape: &Shape,
    particle: f64,
) -> Result<(Vec<FixtureSpec>, usize)> {
    let load: Vec<usize> = (0..fixtures.len())
        .filter(|&k| fixtures[k].motion == RawMotion::Load)
        .collect();
    if load.len() != 1 {
        return Err(cx.err(
            "fixture",
            format!(
                "exactly one fixture moves (motion = \"load\"), got {}",
                load.len()
            ),
        ));
    }
    let load_fixture = load[0];
    let load_direction = unit(
        cx,
        &format!("fixture[{load_fixture}].direction"),
        fixtures[load_fixture].direction,
    )?;
    let mut specs = Vec::with_capacity(fixtures.len());
    for (k, f) in fixtures.iter().enumerate() {
        let fx = fixture(cx, k, f, load_direction)?;
        if specs.iter().any(|s: &FixtureSpec| s.name == fx.name) {
            return Err(cx.err(
                format!("fixture[{k}].name"),
                format!("`{}` names two fixtures", fx.name),
            ));
        }
        touches(cx, k, &fx, shape, particle)?;
        specs.push(fx);
    }
    Ok((specs, load_fixture))
}

/// SCB's a and DCT's a and W: required where the formula has them.
fn formula_sizes(cx: &Ctx, test: &RawTest, shape: &Shape) -> Result<(f64, f64)> {
    let a = test.notch_depth.map(|q| q.si);
    let w = test.width_w.map(|q| q.si);
    match test.kind {
        LabTest::Scb => {
            let a = a.ok_or_else(|| {
                cx.err("test.notch_depth", "missing: T 393's ligament is (r − a)·t")
            })?;
            if !(a > 0.0 && a < 0.5 * shape.diameter) {
                return Err(cx.err(
                    "test.notch_depth",
                    format!(
                        "{:.2} mm must lie between 0 and the radius ({:.2} mm)",
                        a * 1e3,
                        0.5 * shape.diameter * 1e3
                    ),
                ));
            }
            Ok((a, 0.0))
        }
        LabTest::Dct => {
            let a =
                a.ok_or_else(|| cx.err("test.notch_depth", "missing: D7313's ligament is W − a"))?;
            let w =
                w.ok_or_else(|| cx.err("test.width_w", "missing: D7313's ligament is W − a"))?;
            if !(a > 0.0 && w > a && w < shape.diameter) {
                return Err(cx.err(
                    "test.width_w",
                    format!("need 0 < a ({:.2} mm) < W ({:.2} mm) < D", a * 1e3, w * 1e3),
                ));
            }
            Ok((a, w))
        }
        LabTest::IdealCt | LabTest::Idt => {
            for (given, key) in [
                (a.is_some(), "test.notch_depth"),
                (w.is_some(), "test.width_w"),
            ] {
                if given {
                    return Err(cx.err(
                        key,
                        format!("{} has no notch in its formula", test.kind.name()),
                    ));
                }
            }
            Ok((0.0, 0.0))
        }
    }
}

/// A unit `[x, z]` vector from a scene's pair.
fn unit(cx: &Ctx, key: &str, v: Option<[f64; 2]>) -> Result<[f64; 2]> {
    let Some(v) = v else {
        return Err(cx.err(key, "missing: a unit vector [x, z]"));
    };
    let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if !(len.is_finite() && len > 0.0) {
        return Err(cx.err(key, format!("[{}, {}] has no direction", v[0], v[1])));
    }
    Ok([v[0] / len, v[1] / len])
}

/// A fixture's section from its kind and sizes.
fn fixture_shape(cx: &Ctx, k: usize, f: &RawFixture) -> Result<FixtureShape> {
    let key = |field: &str| format!("fixture[{k}].{field}");
    let radius = |cx: &Ctx| -> Result<f64> {
        let r = f.radius.ok_or_else(|| cx.err(key("radius"), "missing"))?;
        let r = cx.positive(&key("radius"), r.si)?;
        cx.plausible(&key("radius"), &ranges::SPECIMEN_SIZE, r);
        Ok(r)
    };
    let shape = match f.kind {
        RawFixtureKind::Cylinder => FixtureShape::Cylinder {
            radius: radius(cx)?,
        },
        RawFixtureKind::Plane => FixtureShape::Plane {
            normal: unit(cx, &key("normal"), f.normal)?,
        },
        RawFixtureKind::Strip => {
            let r = radius(cx)?;
            let w = f
                .width
                .ok_or_else(|| cx.err(key("width"), "missing: the strip's chord width"))?;
            let w = cx.positive(&key("width"), w.si)?;
            if w >= 2.0 * r {
                return Err(cx.err(
                    key("width"),
                    format!(
                        "{:.2} mm is not less than the strip's diameter ({:.2} mm)",
                        w * 1e3,
                        2e3 * r
                    ),
                ));
            }
            FixtureShape::Strip {
                radius: r,
                width: w,
                facing: unit(cx, &key("normal"), f.normal)?,
            }
        }
    };
    for (given, field, kinds) in [
        (
            f.radius.is_some() && f.kind == RawFixtureKind::Plane,
            "radius",
            "a plane",
        ),
        (
            f.width.is_some() && f.kind != RawFixtureKind::Strip,
            "width",
            "only a strip",
        ),
        (
            f.normal.is_some() && f.kind == RawFixtureKind::Cylinder,
            "normal",
            "a cylinder",
        ),
    ] {
        if given {
            return Err(cx.err(key(field), format!("{kinds} has none")));
        }
    }
    Ok(shape)
}

fn fixture(cx: &Ctx, k: usize, f: &RawFixture, load_direction: [f64; 2]) -> Result<FixtureSpec> {
    let key = |field: &str| format!("fixture[{k}].{field}");
    if f.name.trim().is_empty() {
        return Err(cx.err(key("name"), "empty"));
    }
    let shape = fixture_shape(cx, k, f)?;
    let moving = f.motion == RawMotion::Load;
    let direction = match (moving, f.direction) {
        (true, _) => load_direction,
        (false, Some(d)) => unit(cx, &key("direction"), Some(d))?,
        // (+ 0.0: no −0 in messages)
        (false, None) => [0.0 - load_direction[0], 0.0 - load_direction[1]],
    };
    let friction = f.friction.map_or(DEFAULT_FIXTURE_FRICTION, |v| v.0);
    if !(0.0..=2.0).contains(&friction) {
        return Err(cx.err(
            key("friction"),
            format!("must be in [0, 2], got {friction}"),
        ));
    }
    let shear_ratio = f.shear_ratio.map_or(1.0, |v| v.0);
    if !(shear_ratio > 0.0 && shear_ratio <= 10.0) {
        return Err(cx.err(
            key("shear_ratio"),
            format!("must be in (0, 10], got {shear_ratio}"),
        ));
    }
    let damping_ratio = f.damping_ratio.map_or(DEFAULT_FIXTURE_DAMPING, |v| v.0);
    if !(0.0..=1.0).contains(&damping_ratio) {
        return Err(cx.err(
            key("damping_ratio"),
            format!("must be in [0, 1], got {damping_ratio}"),
        ));
    }
    let modulus = match f.modulus {
        Some(q) => {
            let e = cx.positive(&key("modulus"), q.si)?;
            cx.plausible(&key("modulus"), &ranges::MODULUS, e);
            Some(e)
        }
        None => None,
    };
    Ok(FixtureSpec {
        name: f.name.trim().to_string(),
        shape,
        nominal: [f.x.si, f.z.si],
        moving,
        direction,
        friction,
        modulus,
        shear_ratio,
        damping_ratio,
    })
}

/// How far the fixture travels along its direction (approach) before its
/// surface reaches the point `q` (negative: it is past it already); `None`
/// if it never does (the point lies beside its path).
fn travel_to_touch(f: &FixtureSpec, q: [f64; 2]) -> Option<f64> {
    let a = f.direction;
    let w = [q[0] - f.nominal[0], q[1] - f.nominal[1]];
    let aw = a[0] * w[0] + a[1] * w[1];
    match f.shape {
        FixtureShape::Cylinder { radius } => {
            let d2 = w[0] * w[0] + w[1] * w[1];
            if d2 < radius * radius {
                // Inside the cylinder now: it cuts this deep.
                return Some(d2.sqrt() - radius);
            }
            // |w − s·a| = ρ: the first root is where the surface arrives;
            // a point behind it (both roots negative) is never met (a pin
            // in its hole has the specimen all round).
            let disc = aw * aw - d2 + radius * radius;
            let s = aw - disc.max(0.0).sqrt();
            (disc >= 0.0 && s >= 0.0).then_some(s)
        }
        FixtureShape::Plane { normal } => {
            // The face (normal towards the specimen) meets q after
            // s = (w·n)/(a·n) along a.
            let an = a[0] * normal[0] + a[1] * normal[1];
            (an.abs() > 1e-12).then(|| (w[0] * normal[0] + w[1] * normal[1]) / an)
        }
        // A strip's gap is along its own normal; it moves along it.
        FixtureShape::Strip { .. } => f.shape.gap(f.nominal, [q[0], 0.0, q[1]], 0.0).map(|g| g.0),
    }
}

/// A fixture must meet the specimen: moved along its direction (the load
/// fixture's motion, a support's approach) it must reach the shape's
/// points within two particle diameters either way.
fn touches(cx: &Ctx, k: usize, f: &FixtureSpec, shape: &Shape, particle: f64) -> Result<()> {
    let [w, _, h] = shape.bounding_box(1.0);
    let mut gap = f64::INFINITY;
    for i in 0..GAP_GRID {
        for j in 0..GAP_GRID {
            let (x, z) = (
                (i as f64 + 0.5) * w / GAP_GRID as f64,
                (j as f64 + 0.5) * h / GAP_GRID as f64,
            );
            if shape.signed_distance(x, z) >= 0.0 {
                continue;
            }
            if let Some(g) = travel_to_touch(f, [x, z]) {
                gap = gap.min(g);
            }
        }
    }
    let tolerance = 2.0 * particle;
    if !gap.is_finite() || gap > tolerance {
        return Err(cx.err(
            format!("fixture[{k}]"),
            if gap.is_finite() {
                format!(
                    "`{}` does not touch the specimen: {:.2} mm from it along its direction (at most {:.2} mm, two particles, is seated); check x, z and the radius",
                    f.name,
                    gap * 1e3,
                    tolerance * 1e3
                )
            } else {
                format!(
                    "`{}` never meets the specimen moving along [{:.3}, {:.3}] (a support beside the specimen, a span wider than it?)",
                    f.name, f.direction[0], f.direction[1]
                )
            },
        ));
    }
    if gap < -tolerance {
        return Err(cx.err(
            format!("fixture[{k}]"),
            format!(
                "`{}` cuts {:.2} mm into the specimen (at most {:.2} mm is seated): check x, z and the radius",
                f.name,
                -gap * 1e3,
                tolerance * 1e3
            ),
        ));
    }
    Ok(())
}
