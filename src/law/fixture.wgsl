// Particle–fixture contacts (issue 37): the WGSL twin of src/law/fixture.rs
// (the gap of each section, the compression-only spring and dashpot, the
// incremental Coulomb shear kept in the tangent plane), in `acc`.
// A fixture's row, FIXTURE_WORDS `acc` words (host: gpu::fixtures::row):
// kind (0 cylinder, 1 plane, 2 strip), radius, width, direction (x, z: the
// plane's normal or the strip's facing), E_w, α_f, μ, ζ, start (x, z),
// velocity (x, z), ramp time, the strip's cos of its half arc, spare.

const FIXTURE_WORDS: u32 = 16u;

struct FixtureRow {
    kind: u32,
    radius: acc,
    dir: vec2<acc>,
    modulus: acc,
    shear_ratio: acc,
    friction: acc,
    damping_ratio: acc,
    start: vec2<acc>,
    velocity: vec2<acc>,
    ramp: acc,
    cos_half: acc,
}

struct FixtureGap {
    ok: bool,
    gap: acc,
    normal: vec3<acc>,
}

// The signed gap of a sphere of radius `r` whose centre is `d` (x, z) from
// the fixture's position, with the normal from the fixture into it;
// `ok` false where it cannot touch (beside a strip's arc, on an axis).
fn fixture_gap(f: FixtureRow, d: vec2<acc>, r: acc) -> FixtureGap {
    var g: FixtureGap;
    g.ok = false;
    g.gap = acc(0.0);
    g.normal = vec3<acc>(0.0);
    let dist = sqrt(d.x * d.x + d.y * d.y);
    if (f.kind == 1u) {
        g.ok = true;
        g.gap = d.x * f.dir.x + d.y * f.dir.y - r;
        g.normal = vec3<acc>(f.dir.x, 0.0, f.dir.y);
    } else if (dist > 0.0) {
        if (f.kind == 0u) {
            g.ok = true;
            g.gap = dist - f.radius - r;
            g.normal = vec3<acc>(d.x / dist, 0.0, d.y / dist);
        } else if ((d.x * f.dir.x + d.y * f.dir.y) / dist >= f.cos_half) {
            g.ok = true;
            g.gap = f.radius - dist - r;
            g.normal = vec3<acc>(-d.x / dist, 0.0, -d.y / dist);
        }
    }
    return g;
}

// fixture_gap for a centre at `d` = `a` + `w`, the gap computed as the
// reference gap `gap0` at `a` (distance `a_len` from the axis) plus the
// increment of `w`: dist − |a| = (2a·w + w·w)/(dist + |a|), with no
// cancellation of two lengths near the fixture's radius (the f32 path).
fn fixture_gap_from(f: FixtureRow, d: vec2<acc>, w: vec2<acc>, a: vec2<acc>, gap0: acc, a_len: acc) -> FixtureGap {
    var g = fixture_gap(f, d, acc(0.0));
    if (!g.ok) {
        return g;
    }
    if (f.kind == 1u) {
        g.gap = gap0 + w.x * f.dir.x + w.y * f.dir.y;
        return g;
    }
    let dist = sqrt(d.x * d.x + d.y * d.y);
    let grow = (2.0 * (a.x * w.x + a.y * w.y) + w.x * w.x + w.y * w.y) / (dist + a_len);
    if (f.kind == 0u) {
        g.gap = gap0 + grow;
    } else {
        g.gap = gap0 - grow;
    }
    return g;
}

struct FixtureOut {
    force: vec3<acc>,
    torque: vec3<acc>,
    slip: acc,
    damped: acc,
    stored: acc,
}

// `v` less its component along the unit `n`, scaled back to |v|.
fn fixture_project_keeping_length(v: vec3<acc>, n: vec3<acc>) -> vec3<acc> {
    let len = sqrt(dot(v, v));
    if (len == 0.0) {
        return v;
    }
    let t = v - dot(v, n) * n;
    let lt = sqrt(dot(t, t));
    if (lt == 0.0) {
        return vec3<acc>(0.0);
    }
    return t * (len / lt);
}

// One step of a touching contact (overlap δ > 0 along the unit `n`, the
// contact point `arm` from the particle's centre): particle velocity `v`,
// spin `w`, radius `r`, mass `mass`; fixture velocity `vf`; the carried
// shear force in `shear`.
fn fixture_step(
    f: FixtureRow,
    overlap: acc,
    n: vec3<acc>,
    arm: acc,
    v: vec3<acc>,
    w: vec3<acc>,
    r: acc,
    mass: acc,
    vf: vec3<acc>,
    dt: acc,
    shear: ptr<function, vec3<acc>>,
) -> FixtureOut {
    let k_n = acc(3.141592653589793) * f.modulus * r;
    let k_s = f.shear_ratio * k_n;
    let arm_v = -arm * n;
    let rel = v + cross(w, arm_v) - vf;
    let rel_n = dot(rel, n);
    let c_n = 2.0 * f.damping_ratio * sqrt(mass * k_n);
    let f_elastic = k_n * overlap;
    let f_n = max(f_elastic - c_n * rel_n, acc(0.0));
    let dashpot = (f_n - f_elastic) * rel_n * dt;
    let slip = (rel - rel_n * n) * dt;
    var fs = fixture_project_keeping_length(*shear, n) - k_s * slip;
    let limit = f.friction * f_n;
    let trial = sqrt(dot(fs, fs));
    var out: FixtureOut;
    out.slip = acc(0.0);
    if (trial > limit) {
        var scale = acc(0.0);
        if (trial > 0.0) {
            scale = limit / trial;
        }
        fs = fs * scale;
        if (k_s > 0.0) {
            out.slip = limit * (trial - limit) / k_s;
        }
    }
    *shear = fs;
    out.force = f_n * n + fs;
    out.torque = cross(arm_v, fs);
    out.damped = max(-dashpot, acc(0.0));
    var shear_energy = acc(0.0);
    if (k_s > 0.0) {
        shear_energy = dot(fs, fs) / (2.0 * k_s);
    }
    out.stored = 0.5 * k_n * overlap * overlap + shear_energy;
    return out;
}

// The fraction of full speed and the full-speed travel time at time `t`
// on the seating ramp (dem::fixture_model::Fixture::ramp).
fn fixture_ramp(f: FixtureRow, t: acc) -> vec2<acc> {
    if (f.ramp <= 0.0 || t >= f.ramp) {
        return vec2<acc>(1.0, t - 0.5 * max(f.ramp, acc(0.0)));
    }
    return vec2<acc>(t / f.ramp, 0.5 * t * t / f.ramp);
}
