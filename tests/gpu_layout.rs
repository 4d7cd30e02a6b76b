//! The `#[repr(C)]` host structs against naga's layout of the WGSL they
//! mirror: sizes and member offsets, at f32 and at f64 (no GPU needed).

use gkdem::gpu::layout::{LawRow, PackedContact, ParamsF32, ParamsF64, LAW_STRIDE};
use gkdem::gpu::{shader_source, Precision};
use std::mem::{offset_of, size_of};

/// (size, [(member name, offset)]) of WGSL struct `name` in `source`.
fn wgsl_layout(source: &str, name: &str) -> (u32, Vec<(String, u32)>) {
    let module = naga::front::wgsl::parse_str(source).expect("the shader parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    for (handle, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                assert_eq!(layouter[handle].size, *span);
                let m = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return (*span, m);
            }
        }
    }
    panic!("no struct {name}");
}

macro_rules! offsets {
    ($t:ty, $($f:ident),*) => {
        vec![$((stringify!($f).to_string(), offset_of!($t, $f) as u32)),*]
    };
}

#[test]
fn params_match_the_wgsl_layout_at_both_precisions() {
    // The uniform's reals are `acc`: f64 at mixed precision.
    for precision in [Precision::F32, Precision::F64, Precision::Mixed] {
        let src = shader_source(precision, "particle");
        let (size, members) = wgsl_layout(&src, "Params");
        let (host_size, host) = match precision.acc() {
            Precision::F32 => (
                size_of::<ParamsF32>(),
                offsets!(
                    ParamsF32,
                    dt,
                    damping,
                    velocity,
                    spare,
                    n_contacts,
                    n_particles,
                    n_top,
                    n_bottom,
                    hist_len,
                    spare1,
                    spare2,
                    spare3
                ),
            ),
            _ => (
                size_of::<ParamsF64>(),
                offsets!(
                    ParamsF64,
                    dt,
                    damping,
                    velocity,
                    spare,
                    n_contacts,
                    n_particles,
                    n_top,
                    n_bottom,
                    hist_len,
                    spare1,
                    spare2,
                    spare3
                ),
            ),
        };
        assert_eq!(size as usize, host_size, "{precision:?}: size");
        assert_eq!(members, host, "{precision:?}: member offsets");
    }
}

/// The law table's row: every member of the Rust `LawRow` at naga's offset
/// of the WGSL `LawRow`, at both precisions, and the stride as the flat
/// table assumes.
#[test]
fn the_law_row_matches_the_wgsl_layout_at_both_precisions() {
    macro_rules! law_offsets {
        ($r:ty) => {
            offsets!(
                LawRow<$r>,
                am1,
                b_old,
                b_inc,
                b_old_sum,
                inv_denominator,
                inv_maxwell_modulus,
                shear_ratio,
                inv_shear_ratio,
                tensile,
                cohesion,
                strength_friction,
                mode_i,
                mode_ii,
                friction,
                damage_kind
            )
        };
    }
    // The law table is `real`: f32 at mixed precision.
    for precision in [Precision::F32, Precision::F64, Precision::Mixed] {
        let src = shader_source(precision, "contact");
        let (size, members) = wgsl_layout(&src, "LawRow");
        let (host_size, host) = match precision.real() {
            Precision::F32 => (size_of::<LawRow<f32>>(), law_offsets!(f32)),
            _ => (size_of::<LawRow<f64>>(), law_offsets!(f64)),
        };
        assert_eq!(size as usize, host_size, "{precision:?}: size");
        assert_eq!(members, host, "{precision:?}: member offsets");
        assert_eq!(
            host_size,
            LAW_STRIDE * precision.real().size(),
            "{precision:?}: stride"
        );
    }
}

/// The packed contact state: the Rust `PackedContact` (f64) at naga's
/// offsets of the WGSL one at f64 and mixed (the state is `acc`), and at
/// half of them at f32.
#[test]
fn the_packed_contact_state_matches_the_wgsl_layout() {
    let host = offsets!(
        PackedContact,
        normal,
        kelvin_normal,
        shear_displacement,
        shear
    );
    for (precision, per_f64) in [
        (Precision::F64, 1),
        (Precision::Mixed, 1),
        (Precision::F32, 2),
    ] {
        let src = shader_source(precision, "law_test");
        let (size, members) = wgsl_layout(&src, "PackedContact");
        let want: Vec<(String, u32)> = host.iter().map(|(n, o)| (n.clone(), o / per_f64)).collect();
        assert_eq!(
            size as usize,
            size_of::<PackedContact>() / per_f64 as usize,
            "{precision:?}: size"
        );
        assert_eq!(members, want, "{precision:?}: member offsets");
    }
}

/// Every pass parses and validates at every precision (f64 and mixed with
/// the FLOAT64 capability), so a shader error shows up without a GPU.
#[test]
fn every_shader_validates() {
    for precision in [Precision::F32, Precision::F64, Precision::Mixed] {
        for entry in [
            "contact",
            "particle",
            "wall",
            "measures",
            "measures_sum",
            "law_test",
            "two_particle",
        ] {
            let src = shader_source(precision, entry);
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{entry} ({precision:?}): {}", e.emit_to_string(&src)));
            let caps = naga::valid::Capabilities::FLOAT64;
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
                .validate(&module)
                .unwrap_or_else(|e| panic!("{entry} ({precision:?}): {e:?}"));
        }
    }
}

/// The value of `const NAME: u32 = …u;` in the WGSL `src` (of `file`).
fn wgsl_u32_const(src: &str, name: &str, file: &str) -> u64 {
    let decl = format!("const {name}: u32 = ");
    let line = src
        .lines()
        .find(|l| l.starts_with(&decl))
        .unwrap_or_else(|| panic!("no `{decl}` in {file}"));
    line[decl.len()..]
        .trim_end_matches(';')
        .trim_end_matches('u')
        .parse()
        .unwrap_or_else(|e| panic!("{line}: {e}"))
}

/// The host's copy of the measures layout (src/gpu/measures.rs) is the
/// shader's: each mirrored constant has the value `shaders/common/
/// measures.wgsl` declares.
#[test]
fn the_measures_layout_matches_the_wgsl_constants() {
    let src = include_str!("../shaders/common/measures.wgsl");
    for (name, want) in gkdem::gpu::measures::WGSL_MIRROR {
        let got = wgsl_u32_const(src, name, "measures.wgsl");
        assert_eq!(got, want as u64, "{name}: WGSL {got}, host {want}");
    }
}

/// The pair word's constants are the WGSL's, and a word keeps i, j, the law
/// and the flags (notch zone, torque base, tangent axis) apart at the
/// fields' limits; a model beyond them is refused, not truncated.
#[test]
fn the_pair_word_matches_the_wgsl_and_refuses_what_it_cannot_hold() {
    use gkdem::gpu::layout::*;
    let src = include_str!("../shaders/common/params.wgsl");
    for (name, want) in PAIR_WGSL_MIRROR {
        let got = wgsl_u32_const(src, name, "params.wgsl");
        assert_eq!(got, u64::from(want), "{name}: WGSL {got}, host {want}");
    }
    let last = PAIR_INDEX_MASK;
    let all = PairFlags {
        notch_zone: true,
        base_j: true,
        axis: 2,
    };
    let [x, y] = pair_word(last, last, 15, all).expect("fits");
    assert_eq!((x & PAIR_INDEX_MASK, y & PAIR_INDEX_MASK), (last, last));
    assert_eq!((x >> PAIR_LAW_SHIFT) & PAIR_LAW_MASK, 15);
    assert_ne!(x & PAIR_NOTCH_ZONE, 0);
    assert_ne!(x & PAIR_BASE_J, 0);
    assert_eq!(y >> PAIR_AXIS_SHIFT, 2);
    let [x, y] = pair_word(7, 8, 2, PairFlags::default()).expect("fits");
    assert_eq!(
        (x & PAIR_INDEX_MASK, (x >> PAIR_LAW_SHIFT) & PAIR_LAW_MASK),
        (7, 2)
    );
    assert_eq!((x & (PAIR_NOTCH_ZONE | PAIR_BASE_J), y), (0, 8));
    let none = PairFlags::default();
    assert!(pair_word(last + 1, 0, 0, none)
        .unwrap_err()
        .contains("particle"));
    assert!(pair_word(0, last + 1, 0, none)
        .unwrap_err()
        .contains("particle"));
    assert!(pair_word(0, 0, 16, none).unwrap_err().contains("law 16"));
    let bad_axis = PairFlags { axis: 3, ..none };
    assert!(pair_word(0, 0, 0, bad_axis).unwrap_err().contains("axis 3"));
}

/// The tangent basis is orthonormal and right-handed with the normal, its
/// axis the one least aligned with the separation; a vector in the plane
/// comes back from its two components.
#[test]
fn the_tangent_basis_spans_the_contact_plane() {
    use gkdem::gpu::layout::*;
    assert_eq!(tangent_axis([0.1, -0.2, 0.3]), 0);
    assert_eq!(tangent_axis([-0.3, 0.1, 0.2]), 1);
    assert_eq!(tangent_axis([0.3, 0.2, -0.1]), 2);
    assert_eq!(tangent_axis([0.2, 0.2, 0.3]), 0);
    for d in [
        [1.0, 2.0, 3.0],
        [-0.3, 0.1, 0.2],
        [0.0, 0.0, 1.0],
        [5.0, -1e-3, 2.0],
    ] {
        let n = unit(d);
        let [t1, t2] = tangent_basis(n, tangent_axis(d));
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        for (a, b, want) in [
            (t1, t1, 1.0),
            (t2, t2, 1.0),
            (t1, t2, 0.0),
            (t1, n, 0.0),
            (t2, n, 0.0),
        ] {
            assert!((dot(a, b) - want).abs() < 1e-15, "{d:?}");
        }
        // t1 × t2 = n.
        let c = [
            t1[1] * t2[2] - t1[2] * t2[1],
            t1[2] * t2[0] - t1[0] * t2[2],
            t1[0] * t2[1] - t1[1] * t2[0],
        ];
        assert!((dot(c, n) - 1.0).abs() < 1e-15, "{d:?}");
        let v = [
            0.3 * t1[0] - 0.7 * t2[0],
            0.3 * t1[1] - 0.7 * t2[1],
            0.3 * t1[2] - 0.7 * t2[2],
        ];
        assert!((dot(v, t1) - 0.3).abs() < 1e-15 && (dot(v, t2) + 0.7).abs() < 1e-15);
    }
}

/// The default precision is mixed where the adapter has SHADER_F64 and f32
/// where it has not; an explicit precision is kept, and only explicit
/// mixed and f64 demand SHADER_F64. Each precision's storage types are
/// what its shaders declare (`real`, `acc`).
#[test]
fn auto_precision_resolves_by_the_adapter() {
    use Precision::*;
    assert_eq!(Precision::default(), Auto);
    assert_eq!(Auto.resolve(true), Mixed);
    assert_eq!(Auto.resolve(false), F32);
    for p in [F32, Mixed, F64] {
        assert_eq!(p.resolve(false), p);
        assert_eq!(p.resolve(true), p);
    }
    assert!(!Auto.needs_f64() && !F32.needs_f64());
    assert!(Mixed.needs_f64() && F64.needs_f64());
    for (p, real, acc) in [
        (F32, "f32", "f32"),
        (Mixed, "f32", "f64"),
        (F64, "f64", "f64"),
    ] {
        let src = shader_source(p, "contact");
        assert!(src.contains(&format!("alias real = {real};")), "{p:?}");
        assert!(src.contains(&format!("alias acc = {acc};")), "{p:?}");
        assert_eq!(p.real().name(), real);
        assert_eq!(p.acc().name(), acc);
    }
}
