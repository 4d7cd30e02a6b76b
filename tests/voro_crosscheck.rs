//! The Laguerre tessellation against voro++ (through voro_rs, a dev-dependency
//! only) on a packing with aggregates: identical neighbour sets (walls
//! included) and face areas within 1e-9 relative.

use gkdem::specimen::{laguerre, packing};
use voro_rs::prelude::*;

#[test]
fn laguerre_cells_match_voro_plus_plus_radical_tessellation() {
    let size = [16e-3, 12e-3, 20e-3];
    let quiet = gkdem::specimen::Progress::silent();
    let mut p = packing::Packing::default();
    let mut rng = packing::rng(21);
    for (d, n) in [(8e-3, 2usize), (5e-3, 4), (2.8e-3, 20)] {
        packing::place_aggregates(&mut p, &mut rng, size, 0.5 * d, n, 20_000, 0.2, &quiet)
            .expect("place");
    }
    packing::add_mastic(
        &mut p, &mut rng, size, 1.5e-3, 2.0e-3, 1.8e-3, 2.2e-6, &quiet,
    )
    .expect("mastic");
    packing::relax(&mut p, size, 30, &quiet).expect("relax");
    let ours =
        laguerre::tessellate(&p.centres, &p.radii, [0.0; 3], size, 2.0e-3, &quiet).expect("cells");

    // voro++ works best in units near 1: millimetres.
    let mm: Vec<[f64; 3]> = p
        .centres
        .iter()
        .map(|c| [c[0] * 1e3, c[1] * 1e3, c[2] * 1e3])
        .collect();
    let mut con = ContainerRad::new(
        [0.0; 3],
        [size[0] * 1e3, size[1] * 1e3, size[2] * 1e3],
        [8, 6, 10],
        [false; 3],
    );
    for (i, c) in mm.iter().enumerate() {
        con.put(i as i32, *c, p.radii[i] * 1e3);
    }
    let mut lp = LoopAll::of_container_rad(&mut con);
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    if lp.start() {
        loop {
            let id = lp.particle_id() as usize;
            let cell: Option<VoroCellNbr> = con.compute_cell(&mut lp);
            if let Some(mut cell) = cell {
                let nb = cell.neighbors();
                let areas = cell.face_areas();
                let mut theirs: Vec<(i64, f64)> = nb
                    .iter()
                    .zip(&areas)
                    .map(|(&n, &a)| (n as i64, a * 1e-6))
                    .filter(|&(_, a)| a > 1e-9 * 1e-6)
                    .collect();
                theirs.sort_by_key(|f| f.0);
                let mut mine: Vec<(i64, f64)> = ours.faces[id]
                    .iter()
                    .map(|f| (f.neighbour, f.area))
                    .filter(|&(_, a)| a > 1e-9 * 1e-6)
                    .collect();
                mine.sort_by_key(|f| f.0);
                let n_mine: Vec<i64> = mine.iter().map(|f| f.0).collect();
                let n_theirs: Vec<i64> = theirs.iter().map(|f| f.0).collect();
                assert_eq!(n_mine, n_theirs, "cell {id}: neighbour sets differ");
                for (a, b) in mine.iter().zip(&theirs) {
                    let rel = (a.1 - b.1).abs() / a.1.max(b.1);
                    worst = worst.max(rel);
                    assert!(
                        rel < 1e-9,
                        "cell {id} face {}: {} vs {} (rel {rel:e})",
                        a.0,
                        a.1,
                        b.1
                    );
                }
                let vol = cell.volume() * 1e-9;
                assert!(
                    (vol - ours.volumes[id]).abs() / vol < 1e-9,
                    "cell {id} volume"
                );
                checked += 1;
            }
            if !lp.inc() {
                break;
            }
        }
    }
    assert_eq!(
        checked,
        p.centres.len(),
        "voro++ computed {checked} of {} cells",
        p.centres.len()
    );
    eprintln!("checked {checked} cells against voro++, worst face-area difference {worst:e}");
}
