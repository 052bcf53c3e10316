//! VTK XML unstructured grid (`.vtu`) of a plane mesh, for ParaView and friends, and the
//! `.pvd` collection that groups several of them (e.g. the mode shapes of a sweep, one
//! frequency per entry).
//!
//! Points are written as (x, z, 0): the model's plane is the viewer's x–y plane with z up on
//! screen. Cells are `VTK_QUAD` (type 9). Point fields are 2-vectors written with a zero third
//! component (so they can warp the mesh); cell fields are scalars.
//!
//! Every `DataArray` is binary, zlib-compressed, inline (`format="binary"`, the file's
//! `compressor="vtkZLibDataCompressor"`, `header_type="UInt64"`): the little-endian values are
//! cut into blocks of [`BLOCK`] bytes, each block compressed with zlib; the array's text is
//! the base64 of the header — block count, block size, size of the last block (0 when it is
//! full), each block's compressed size, as UInt64 — followed by the base64 of the compressed
//! blocks, each base64 with its own padding, as VTK writes and reads it. The file stays XML,
//! and its values are the bits of the model's doubles.

use std::io::Write;

use flate2::write::ZlibEncoder;
use flate2::Compression;

use crate::track::plane::mesh::PlaneMesh;

/// VTK cell type of a four-node quadrilateral.
const VTK_QUAD: u8 = 9;

/// Uncompressed bytes per compressed block (VTK's default).
pub const BLOCK: usize = 32 * 1024;

/// The `compressor` attribute of the files.
pub const COMPRESSOR: &str = "vtkZLibDataCompressor";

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
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64" compressor="{COMPRESSOR}">"#
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    writeln!(
        w,
        r#"<Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        mesh.nodes.len(),
        mesh.elements.len()
    )?;
    writeln!(w, "<Points>")?;
    let vec3 = |v: &[[f64; 2]]| -> Vec<u8> {
        v.iter()
            .flat_map(|p| [p[0], p[1], 0.0])
            .flat_map(f64::to_le_bytes)
            .collect()
    };
    array(w, "Float64", None, Some(3), &vec3(&mesh.nodes))?;
    writeln!(w, "</Points>")?;
    writeln!(w, "<Cells>")?;
    let conn: Vec<u8> = mesh
        .elements
        .iter()
        .flat_map(|e| e.nodes)
        .flat_map(|n| (n as i64).to_le_bytes())
        .collect();
    array(w, "Int64", Some("connectivity"), None, &conn)?;
    let offsets: Vec<u8> = (1..=mesh.elements.len())
        .flat_map(|k| (4 * k as i64).to_le_bytes())
        .collect();
    array(w, "Int64", Some("offsets"), None, &offsets)?;
    array(
        w,
        "UInt8",
        Some("types"),
        None,
        &vec![VTK_QUAD; mesh.elements.len()],
    )?;
    writeln!(w, "</Cells>")?;
    writeln!(w, "<PointData>")?;
    for (name, f) in point_fields {
        array(w, "Float64", Some(name), Some(3), &vec3(f))?;
    }
    writeln!(w, "</PointData>")?;
    writeln!(w, "<CellData>")?;
    let f64s =
        |v: &mut dyn Iterator<Item = f64>| -> Vec<u8> { v.flat_map(f64::to_le_bytes).collect() };
    let thickness = f64s(&mut mesh.elements.iter().map(|e| e.thickness));
    array(w, "Float64", Some("thickness"), None, &thickness)?;
    let material: Vec<u8> = mesh
        .elements
        .iter()
        .flat_map(|e| (e.material as i64).to_le_bytes())
        .collect();
    array(w, "Int64", Some("material"), None, &material)?;
    for (name, f) in cell_fields {
        array(
            w,
            "Float64",
            Some(name),
            None,
            &f64s(&mut f.iter().copied()),
        )?;
    }
    writeln!(w, "</CellData>")?;
    writeln!(w, "</Piece>\n</UnstructuredGrid>\n</VTKFile>")?;
    Ok(())
}

/// One `DataArray` of `bytes` (little-endian values of type `ty`), compressed and encoded.
fn array(
    w: &mut dyn Write,
    ty: &str,
    name: Option<&str>,
    components: Option<usize>,
    bytes: &[u8],
) -> std::io::Result<()> {
    write!(w, r#"<DataArray type="{ty}""#)?;
    if let Some(n) = name {
        write!(w, r#" Name="{}""#, escape(n))?;
    }
    if let Some(c) = components {
        write!(w, r#" NumberOfComponents="{c}""#)?;
    }
    writeln!(w, r#" format="binary">"#)?;
    writeln!(w, "{}", compressed_base64(bytes)?)?;
    writeln!(w, "</DataArray>")
}

/// `bytes` as VTK's zlib-compressed inline binary: the base64 of the UInt64 header, then the
/// base64 of the compressed blocks.
pub fn compressed_base64(bytes: &[u8]) -> std::io::Result<String> {
    let mut header: Vec<u64> = Vec::new();
    let mut data = Vec::new();
    let blocks: Vec<&[u8]> = bytes.chunks(BLOCK).collect();
    header.push(blocks.len() as u64);
    header.push(BLOCK as u64);
    header.push((bytes.len() % BLOCK) as u64);
    for b in &blocks {
        let mut z = ZlibEncoder::new(Vec::with_capacity(b.len() / 2 + 64), Compression::default());
        z.write_all(b)?;
        let c = z.finish()?;
        header.push(c.len() as u64);
        data.extend_from_slice(&c);
    }
    let header: Vec<u8> = header.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut s = base64(&header);
    s.push_str(&base64(&data));
    Ok(s)
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// `s` with the XML special characters escaped, for attribute values.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes a ParaView collection (`.pvd`) of `entries`: each a time value (e.g. the frequency
/// [Hz] of a mode shape; ParaView's time slider steps through them) and the `.vtu` file,
/// relative to the collection.
pub fn write_pvd(entries: &[(f64, &str)], w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "<Collection>")?;
    for (t, file) in entries {
        if !t.is_finite() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("collection entry `{file}` has the time {t}"),
            ));
        }
        writeln!(
            w,
            r#"<DataSet timestep="{t}" group="" part="0" file="{}"/>"#,
            escape(file)
        )?;
    }
    writeln!(w, "</Collection>\n</VTKFile>")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(raw.as_bytes()), enc);
        }
    }
}
