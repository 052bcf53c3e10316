//! VTK XML unstructured grid (`.vtu`, ASCII) of a plane mesh, for ParaView and friends.
//!
//! Points are written as (x, z, 0): the model's plane is the viewer's x–y plane with z up on
//! screen. Cells are `VTK_QUAD` (type 9). Point fields are 2-vectors written with a zero third
//! component (so they can warp the mesh); cell fields are scalars.

use std::io::Write;

use crate::track::plane::mesh::PlaneMesh;

/// VTK cell type of a four-node quadrilateral.
const VTK_QUAD: u8 = 9;

/// Writes `mesh` with the point vectors `point_fields` (one `[f64; 2]` per node) and the cell
/// scalars `cell_fields` (one value per element). The element thickness and material index are
/// always written as cell data. Lengths that do not match the mesh are an error.
pub fn write_vtu(
    mesh: &PlaneMesh,
    point_fields: &[(&str, &[[f64; 2]])],
    cell_fields: &[(&str, &[f64])],
    w: &mut dyn Write,
) -> std::io::Result<()> {
    let bad = |what: &str, name: &str, n: usize, want: usize| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{what} field `{name}` has {n} values for {want}"),
        )
    };
    for (name, f) in point_fields {
        if f.len() != mesh.nodes.len() {
            return Err(bad("point", name, f.len(), mesh.nodes.len()));
        }
    }
    for (name, f) in cell_fields {
        if f.len() != mesh.elements.len() {
            return Err(bad("cell", name, f.len(), mesh.elements.len()));
        }
    }
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    writeln!(
        w,
        r#"<Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        mesh.nodes.len(),
        mesh.elements.len()
    )?;
    writeln!(w, "<Points>")?;
    writeln!(
        w,
        r#"<DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )?;
    for p in &mesh.nodes {
        writeln!(w, "{:e} {:e} 0", p[0], p[1])?;
    }
    writeln!(w, "</DataArray>\n</Points>")?;
    writeln!(w, "<Cells>")?;
    writeln!(
        w,
        r#"<DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for e in &mesh.elements {
        let n = e.nodes;
        writeln!(w, "{} {} {} {}", n[0], n[1], n[2], n[3])?;
    }
    writeln!(w, "</DataArray>")?;
    writeln!(
        w,
        r#"<DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for k in 1..=mesh.elements.len() {
        writeln!(w, "{}", 4 * k)?;
    }
    writeln!(w, "</DataArray>")?;
    writeln!(w, r#"<DataArray type="UInt8" Name="types" format="ascii">"#)?;
    for _ in &mesh.elements {
        writeln!(w, "{VTK_QUAD}")?;
    }
    writeln!(w, "</DataArray>\n</Cells>")?;
    writeln!(w, "<PointData>")?;
    for (name, f) in point_fields {
        writeln!(
            w,
            r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
        )?;
        for v in f.iter() {
            writeln!(w, "{:e} {:e} 0", v[0], v[1])?;
        }
        writeln!(w, "</DataArray>")?;
    }
    writeln!(w, "</PointData>")?;
    writeln!(w, "<CellData>")?;
    let thickness: Vec<String> = mesh
        .elements
        .iter()
        .map(|e| format!("{:e}", e.thickness))
        .collect();
    let material: Vec<String> = mesh
        .elements
        .iter()
        .map(|e| e.material.to_string())
        .collect();
    scalars(w, "Float64", "thickness", &thickness)?;
    scalars(w, "Int64", "material", &material)?;
    for (name, f) in cell_fields {
        let v: Vec<String> = f.iter().map(|v| format!("{v:e}")).collect();
        scalars(w, "Float64", name, &v)?;
    }
    writeln!(w, "</CellData>")?;
    writeln!(w, "</Piece>\n</UnstructuredGrid>\n</VTKFile>")?;
    Ok(())
}

/// One scalar `DataArray` of already formatted values, one per line.
fn scalars(w: &mut dyn Write, ty: &str, name: &str, values: &[String]) -> std::io::Result<()> {
    writeln!(w, r#"<DataArray type="{ty}" Name="{name}" format="ascii">"#)?;
    for v in values {
        writeln!(w, "{v}")?;
    }
    writeln!(w, "</DataArray>")
}
