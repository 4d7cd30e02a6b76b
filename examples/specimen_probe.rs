use gkdem::specimen::*;
fn main() {
    let full = std::env::args().nth(1).as_deref() == Some("full");
    let t = if full { 50e-3 } else { 6.25e-3 };
    let spec = SpecimenSpec {
        aggregate_overlap_max: 0.2,
        kind: "mastic".into(),
        size: [50e-3, t, 80e-3],
        seed: 1,
        mastic_diameter: [1.5e-3, 2.0e-3],
        mastic_volume: 50e-3 * t * 80e-3,
        aggregates: vec![],
        notch_depth: 8e-3,
        notch_height: 8e-3,
        relax_sweeps: packing::RELAX_SWEEPS,
    };
    let s = generate(&spec).unwrap();
    println!("{}", serde_json::to_string_pretty(&s.stats).unwrap());
}
