//! VTK files of a study (`study --vtk`, or `[output] vtk = true` in the case file), for
//! ParaView and anything else that reads VTK XML:
//!
//! - `vtk/<label>-<N>.pvd`: one collection per run (scheme `label` at resolution `N`), every
//!   output time with the time reached (n dt) as its time step; part 0 is the mesh, part 1 the
//!   particles (particle schemes). Opening it in ParaView loads the whole time series.
//! - `vtk/<label>-<N>/mesh_<k>.vti`: ImageData over the mesh, cell data `T` (the scheme's
//!   temperature on the mesh: the cells themselves for a finite-volume scheme, the
//!   heat-capacity-weighted mean of the particles in each cell for a particle scheme; NaN in a
//!   cell without one), `phase_fraction` (the share of the cell's samples that are of phase 1
//!   and above: the liquid of a two-phase case) and, where the fluid moves, `velocity` (cell
//!   centre, the mean of each cell's two faces) [m/s].
//! - `vtk/<label>-<N>/particles_<k>.vtp` (particle schemes): PolyData, one vertex per
//!   particle, point data `T` [K], `phase`, `id` (the particle's index, which a run keeps),
//!   `heat_capacity` [J/K], `T_reference` [K] where the case has a reference and `consistency`
//!   (`|phi_i - 1|`, the particle's volume sum against the Eulerian density) where the scheme
//!   has one; field data `consistency_mean` and `consistency_max` where measured at that step.
//!
//! Output `k` is the k-th of the run's outputs (0: the initial state). Every file carries its
//! time as field data `TIME`. Arrays are inline binary (base64 of a UInt64 byte count and the
//! little-endian values), the format VTK's own XML writers use without compression.
//!
//! Written here rather than with a VTK crate: the one that exists (`vtkio`) has had no stable
//! release since 2021, its current one is a release candidate, it writes no `.pvd`
//! collection, and it pulls in three compression libraries this writer does not need.

use crate::study::{MeshState, OutputRow, Run};
use anyhow::{anyhow, Result};
use base64::Engine;
use std::fmt::Write as _;

/// The values of one data array.
pub enum Values<'a> {
    F64(&'a [f64]),
    U8(&'a [u8]),
    I64(&'a [i64]),
}

impl Values<'_> {
    fn type_name(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::U8(_) => "UInt8",
            Values::I64(_) => "Int64",
        }
    }
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U8(v) => v.len(),
            Values::I64(v) => v.len(),
        }
    }
    fn bytes(&self) -> Vec<u8> {
        match self {
            Values::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::U8(v) => v.to_vec(),
            Values::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
}

/// A named array of `components` values per tuple.
pub struct Array<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: Values<'a>,
}

/// Text safe inside a double-quoted XML attribute.
fn attr(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A `<DataArray>` element, inline binary: base64 of the byte count (UInt64) and the bytes,
/// one stream.
fn data_array(out: &mut String, a: &Array) {
    let bytes = a.values.bytes();
    let mut raw = (bytes.len() as u64).to_le_bytes().to_vec();
    raw.extend_from_slice(&bytes);
    let text = base64::engine::general_purpose::STANDARD.encode(&raw);
    let _ = writeln!(
        out,
        "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" NumberOfTuples=\"{}\" format=\"binary\">{text}</DataArray>",
        a.values.type_name(),
        attr(a.name),
        a.components,
        a.values.len() / a.components.max(1)
    );
}

fn header(kind: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    )
}

fn field_data(out: &mut String, fields: &[(&str, f64)]) {
    out.push_str("<FieldData>\n");
    for (name, v) in fields {
        data_array(out, &Array { name, components: 1, values: Values::F64(std::slice::from_ref(v)) });
    }
    out.push_str("</FieldData>\n");
}

/// ImageData of `n` cells of size `d` [m] from the origin, with cell data in x-fastest order.
pub fn image_data(n: [usize; 3], d: [f64; 3], fields: &[(&str, f64)], cells: &[Array]) -> String {
    let extent = format!("0 {} 0 {} 0 {}", n[0], n[1], n[2]);
    let mut s = header("ImageData");
    let _ = writeln!(s, "<ImageData WholeExtent=\"{extent}\" Origin=\"0 0 0\" Spacing=\"{} {} {}\">", d[0], d[1], d[2]);
    field_data(&mut s, fields);
    let _ = writeln!(s, "<Piece Extent=\"{extent}\">\n<PointData>\n</PointData>\n<CellData>");
    cells.iter().for_each(|a| data_array(&mut s, a));
    s.push_str("</CellData>\n</Piece>\n</ImageData>\n</VTKFile>\n");
    s
}

/// PolyData of points `xyz` (x, y, z per point), one vertex cell per point, with point data.
pub fn poly_points(xyz: &[f64], fields: &[(&str, f64)], points: &[Array]) -> String {
    let n = xyz.len() / 3;
    let mut s = header("PolyData");
    s.push_str("<PolyData>\n");
    field_data(&mut s, fields);
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("<PointData>\n");
    points.iter().for_each(|a| data_array(&mut s, a));
    s.push_str("</PointData>\n<Points>\n");
    data_array(&mut s, &Array { name: "Points", components: 3, values: Values::F64(xyz) });
    s.push_str("</Points>\n<Verts>\n");
    let conn: Vec<i64> = (0..n as i64).collect();
    let offsets: Vec<i64> = (1..=n as i64).collect();
    data_array(&mut s, &Array { name: "connectivity", components: 1, values: Values::I64(&conn) });
    data_array(&mut s, &Array { name: "offsets", components: 1, values: Values::I64(&offsets) });
    s.push_str("</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// A `.pvd` collection: (time [s], part, file relative to the collection).
pub fn collection(entries: &[(f64, usize, String)]) -> String {
    let mut s = header("Collection");
    s.push_str("<Collection>\n");
    for (t, part, file) in entries {
        let _ = writeln!(s, "<DataSet timestep=\"{t}\" group=\"\" part=\"{part}\" file=\"{}\"/>", attr(file));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

/// Reorder an `[nx, ny, nz]` array into VTK's x-fastest order.
fn x_fastest(a: &ndarray::Array3<f64>) -> Vec<f64> {
    a.view().reversed_axes().iter().copied().collect()
}

/// The mesh file of one output.
fn mesh_file(m: &MeshState, o: &OutputRow) -> String {
    let mesh = &m.mesh;
    let [nx, ny, nz] = mesh.n;
    // share of each cell's samples in phase >= 1
    let mut count = ndarray::Array3::<f64>::zeros((nx, ny, nz));
    let mut above = ndarray::Array3::<f64>::zeros((nx, ny, nz));
    let s = &o.snapshot;
    for i in 0..s.t.len() {
        let c = mesh.cell_of([s.x[i], s.y[i], s.z[i]]);
        count[c] += 1.0;
        above[c] += f64::from(u8::from(s.phase[i] >= 1));
    }
    above.zip_mut_with(&count, |a, &n| *a = if n > 0.0 { *a / n } else { f64::NAN });
    let t = x_fastest(&m.t);
    let phase = x_fastest(&above);
    let mut cells = vec![
        Array { name: "T", components: 1, values: Values::F64(&t) },
        Array { name: "phase_fraction", components: 1, values: Values::F64(&phase) },
    ];
    let velocity: Vec<f64>;
    if let Some(v) = &m.velocity {
        let [u, vv, w] = [x_fastest(&v[0]), x_fastest(&v[1]), x_fastest(&v[2])];
        velocity = (0..u.len()).flat_map(|i| [u[i], vv[i], w[i]]).collect();
        cells.push(Array { name: "velocity", components: 3, values: Values::F64(&velocity) });
    }
    image_data(mesh.n, [mesh.dx(0), mesh.dx(1), mesh.dx(2)], &[("TIME", o.time)], &cells)
}

/// The particle file of one output.
fn particle_file(r: &Run, o: &OutputRow) -> String {
    let s = &o.snapshot;
    let xyz: Vec<f64> = (0..s.t.len()).flat_map(|i| [s.x[i], s.y[i], s.z[i]]).collect();
    let id: Vec<i64> = (0..s.t.len() as i64).collect();
    let mut points = vec![
        Array { name: "T", components: 1, values: Values::F64(&s.t) },
        Array { name: "phase", components: 1, values: Values::U8(&s.phase) },
        Array { name: "id", components: 1, values: Values::I64(&id) },
        Array { name: "heat_capacity", components: 1, values: Values::F64(&s.w) },
    ];
    if s.exact.len() == s.t.len() {
        points.push(Array { name: "T_reference", components: 1, values: Values::F64(&s.exact) });
    }
    if s.consistency.len() == s.t.len() {
        points.push(Array { name: "consistency", components: 1, values: Values::F64(&s.consistency) });
    }
    let mut fields = vec![("TIME", o.time)];
    if let Some(c) = r.consistency.iter().find(|c| c.0 == o.step) {
        fields.push(("consistency_mean", c.2.mean));
        fields.push(("consistency_max", c.2.max));
    }
    poly_points(&xyz, &fields, &points)
}

/// Write every run's VTK files under `out/vtk` through `put` (name relative to `out`, bytes).
/// `particles(run)` says whether a run's samples are particles.
pub fn write(
    runs: &[Run],
    particles: &dyn Fn(&Run) -> bool,
    put: &mut dyn FnMut(&str, Vec<u8>) -> Result<()>,
) -> Result<()> {
    for r in runs {
        let stem = format!("{}-{}", r.label, r.resolution);
        let mut entries = Vec::new();
        let mut last_step = None;
        for (k, o) in r.outputs.iter().enumerate() {
            // two output times that reach the same step are one state
            if last_step == Some(o.step) {
                continue;
            }
            last_step = Some(o.step);
            let m = o.mesh.as_ref().ok_or_else(|| {
                anyhow!(
                    "run `{stem}`: output at t = {} s holds no mesh state (the run was made without VTK output)",
                    o.time
                )
            })?;
            let mesh_name = format!("{stem}/mesh_{k:03}.vti");
            put(&format!("vtk/{mesh_name}"), mesh_file(m, o).into_bytes())?;
            entries.push((o.time, 0, mesh_name));
            if particles(r) {
                let name = format!("{stem}/particles_{k:03}.vtp");
                put(&format!("vtk/{name}"), particle_file(r, o).into_bytes())?;
                entries.push((o.time, 1, name));
            }
        }
        put(&format!("vtk/{stem}.pvd"), collection(&entries).into_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline binary array is base64 of the byte count then the values, one stream: the
    /// decoded bytes give back the count and every value bit for bit.
    #[test]
    fn a_data_array_decodes_to_its_count_and_values() {
        let v = [1.5, -2.25e-7, f64::NAN, 300.0];
        let mut s = String::new();
        data_array(&mut s, &Array { name: "T", components: 1, values: Values::F64(&v) });
        let text = s.split('>').nth(1).unwrap().split('<').next().unwrap();
        let raw = base64::engine::general_purpose::STANDARD.decode(text).unwrap();
        assert_eq!(u64::from_le_bytes(raw[..8].try_into().unwrap()), 32);
        let back: Vec<u64> = raw[8..].chunks(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(back, v.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert!(s.contains("type=\"Float64\" Name=\"T\""), "{s}");
    }

    /// Cell data goes x fastest: the value of cell (i, j, k) sits at i + nx (j + ny k).
    #[test]
    fn mesh_arrays_run_x_fastest() {
        let a = ndarray::Array3::from_shape_fn((3, 2, 2), |(i, j, k)| (100 * k + 10 * j + i) as f64);
        let v = x_fastest(&a);
        for (i, j, k) in [(0, 0, 0), (2, 0, 0), (1, 1, 0), (2, 1, 1)] {
            assert_eq!(v[i + 3 * (j + 2 * k)], a[[i, j, k]]);
        }
    }

    /// A file name in a collection is escaped for its attribute.
    #[test]
    fn collection_names_are_escaped() {
        let c = collection(&[(1.0, 0, "a&b\"c.vti".into())]);
        assert!(c.contains("file=\"a&amp;b&quot;c.vti\""), "{c}");
    }
}
