//! VTK XML unstructured grids (`.vtu`, ASCII): the one VTK format that
//! ParaView, the `vtk` Python package and meshio all read (meshio has no
//! reader for legacy POLYDATA, nor for `.vtp`). Particles are vertex cells
//! at their centres, contacts line cells between the two centres.
//!
//! ASCII rather than base64 binary: the files stay greppable and diffable,
//! and every value is written with Rust's shortest round-trip formatting,
//! so an f64 reads back bit for bit.

use std::fmt::Write as _;

/// The values of one data array.
pub enum Values<'a> {
    /// One f64 per point or cell.
    F64(&'a [f64]),
    /// A 3-vector per point or cell.
    Vec3(&'a [[f64; 3]]),
    /// One small integer per point or cell (codes: phase, type, zone).
    U8(Vec<u8>),
}

impl Values<'_> {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::Vec3(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }
}

/// A named data array.
pub struct Array<'a> {
    /// Array name as ParaView shows it.
    pub name: &'a str,
    /// Its values.
    pub values: Values<'a>,
}

/// The cells of the grid.
pub enum Cells<'a> {
    /// One vertex cell per point (particles).
    Vertices,
    /// One line cell per pair of point indices (contacts).
    Lines(&'a [[u32; 2]]),
}

/// VTK cell type codes.
const VTK_VERTEX: u8 = 1;
const VTK_LINE: u8 = 3;

fn data_array(t: &mut String, a: &Array) {
    let (ty, comps) = match a.values {
        Values::F64(_) => ("Float64", 1),
        Values::Vec3(_) => ("Float64", 3),
        Values::U8(_) => ("UInt8", 1),
    };
    let _ = writeln!(
        t,
        "<DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{comps}\" format=\"ascii\">",
        a.name
    );
    match &a.values {
        Values::F64(v) => join(t, v.iter().copied()),
        Values::Vec3(v) => join(t, v.iter().flatten().copied()),
        Values::U8(v) => {
            for chunk in v.chunks(32) {
                for (k, x) in chunk.iter().enumerate() {
                    if k > 0 {
                        t.push(' ');
                    }
                    let _ = write!(t, "{x}");
                }
                t.push('\n');
            }
        }
    }
    t.push_str("</DataArray>\n");
}

/// Floats, six to a line, in shortest round-trip form (`{:?}` of f64 is
/// exact and never prints `inf` as a number VTK would misread: a
/// non-finite value is written as `nan`, which VTK and numpy read).
fn join(t: &mut String, values: impl Iterator<Item = f64>) {
    for (k, x) in values.enumerate() {
        if k > 0 {
            t.push(if k % 6 == 0 { '\n' } else { ' ' });
        }
        if x.is_finite() {
            let _ = write!(t, "{x:?}");
        } else {
            t.push_str("nan");
        }
    }
    t.push('\n');
}

/// The `.vtu` text of a grid of `points` (m) with `cells`, dataset-level
/// `field` values (name, value), and point and cell arrays.
pub fn unstructured(
    points: &[[f64; 3]],
    cells: &Cells,
    field: &[(&str, f64)],
    point_data: &[Array],
    cell_data: &[Array],
) -> String {
    let np = points.len();
    let nc = match cells {
        Cells::Vertices => np,
        Cells::Lines(l) => l.len(),
    };
    debug_assert!(point_data.iter().all(|a| a.values.len() == np));
    debug_assert!(cell_data.iter().all(|a| a.values.len() == nc));
    let mut t = String::with_capacity(np * 80 + nc * 40);
    t.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n",
    );
    if !field.is_empty() {
        t.push_str("<FieldData>\n");
        for (name, v) in field {
            let _ = writeln!(
                t,
                "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">"
            );
            join(&mut t, std::iter::once(*v));
            t.push_str("</DataArray>\n");
        }
        t.push_str("</FieldData>\n");
    }
    let _ = writeln!(t, "<Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">");
    t.push_str("<Points>\n");
    data_array(
        &mut t,
        &Array {
            name: "Points",
            values: Values::Vec3(points),
        },
    );
    t.push_str("</Points>\n<Cells>\n");
    t.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    match cells {
        Cells::Vertices => ints(&mut t, 0..np as u64),
        Cells::Lines(l) => ints(&mut t, l.iter().flatten().map(|&i| i as u64)),
    }
    t.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let per = match cells {
        Cells::Vertices => 1,
        Cells::Lines(_) => 2,
    };
    ints(&mut t, (1..=nc as u64).map(|k| k * per));
    t.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    let code = match cells {
        Cells::Vertices => VTK_VERTEX,
        Cells::Lines(_) => VTK_LINE,
    };
    ints(&mut t, (0..nc).map(|_| code as u64));
    t.push_str("</DataArray>\n</Cells>\n");
    for (tag, arrays) in [("PointData", point_data), ("CellData", cell_data)] {
        if arrays.is_empty() {
            continue;
        }
        let _ = writeln!(t, "<{tag}>");
        for a in arrays {
            data_array(&mut t, a);
        }
        let _ = writeln!(t, "</{tag}>");
    }
    t.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    t
}

fn ints(t: &mut String, values: impl Iterator<Item = u64>) {
    for (k, x) in values.enumerate() {
        if k > 0 {
            t.push(if k % 16 == 0 { '\n' } else { ' ' });
        }
        let _ = write!(t, "{x}");
    }
    t.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_point_line_grid_is_well_formed() {
        let pts = [[0.0, 0.0, 0.0], [1e-3, 0.5, -2.0]];
        let t = unstructured(
            &pts,
            &Cells::Lines(&[[0, 1]]),
            &[("time_s", 0.25)],
            &[Array {
                name: "radius",
                values: Values::F64(&[1e-3, 2e-3]),
            }],
            &[Array {
                name: "type",
                values: Values::U8(vec![2]),
            }],
        );
        assert!(t.contains("NumberOfPoints=\"2\" NumberOfCells=\"1\""));
        assert!(t.contains("\n0 1\n</DataArray>"), "{t}");
        assert!(t.contains("Name=\"offsets\" format=\"ascii\">\n2\n"), "{t}");
        assert!(t.contains("Name=\"types\" format=\"ascii\">\n3\n"), "{t}");
        // Shortest round-trip floats: what was written reads back exactly.
        assert!(t.contains("0.001 0.5 -2.0"), "{t}");
        assert!(t.contains("0.001 0.002"), "{t}");
        assert_eq!(
            t.matches("<DataArray").count(),
            t.matches("</DataArray>").count()
        );
    }
}
