//! VTK XML writers: particles as an UnstructuredGrid of vertices with
//! appended raw little-endian binary arrays, and the PVD collection.

use super::{write_atomic, OutputError};
use std::fmt::Write as _;
use std::path::Path;

/// One point-data array.
pub struct Array<'a> {
    /// Field name.
    pub name: &'a str,
    /// Components per point (1, 3 or 9).
    pub components: usize,
    /// Values, `components` per point.
    pub values: Vec<f64>,
}

/// Builds the bytes of a VTU file of `points` (x, y, z per point) with
/// one vertex cell per point and the given point arrays.
pub fn vtu_bytes(points: &[[f64; 3]], arrays: &[Array<'_>]) -> Vec<u8> {
    let n = points.len();
    let mut header = String::new();
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    let mut offset = 0usize;
    let mut push = |blob: Vec<u8>, blobs: &mut Vec<Vec<u8>>| {
        let at = offset;
        offset += 8 + blob.len();
        blobs.push(blob);
        at
    };
    let f64s = |v: &mut dyn Iterator<Item = f64>| -> Vec<u8> { v.flat_map(f64::to_le_bytes).collect() };
    let i64s = |v: &mut dyn Iterator<Item = i64>| -> Vec<u8> { v.flat_map(i64::to_le_bytes).collect() };

    header.push_str("<?xml version=\"1.0\"?>\n");
    header.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    header.push_str("<UnstructuredGrid>\n");
    let _ = writeln!(header, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    header.push_str("<PointData>\n");
    for a in arrays {
        debug_assert_eq!(a.values.len(), a.components * n);
        let at = push(f64s(&mut a.values.iter().copied()), &mut blobs);
        let _ = writeln!(
            header,
            "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{at}\"/>",
            a.name, a.components
        );
    }
    header.push_str("</PointData>\n<Points>\n");
    let at = push(f64s(&mut points.iter().flatten().copied()), &mut blobs);
    let _ = writeln!(
        header,
        "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{at}\"/>"
    );
    header.push_str("</Points>\n<Cells>\n");
    let at = push(i64s(&mut (0..n as i64)), &mut blobs);
    let _ = writeln!(
        header,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{at}\"/>"
    );
    let at = push(i64s(&mut (1..=n as i64)), &mut blobs);
    let _ = writeln!(
        header,
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{at}\"/>"
    );
    let at = push(vec![1u8; n], &mut blobs); // VTK_VERTEX
    let _ = writeln!(
        header,
        "<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{at}\"/>"
    );
    header.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_");
    let mut bytes = header.into_bytes();
    for b in blobs {
        bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&b);
    }
    bytes.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    bytes
}

/// One entry of a PVD collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulated time (s).
    pub time: f64,
    /// Part (0 particles; later parts for cracks).
    pub part: usize,
    /// File name relative to the PVD.
    pub file: String,
}

/// Writes a PVD collection atomically.
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), OutputError> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for e in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:e}\" group=\"\" part=\"{}\" file=\"{}\"/>",
            e.time, e.part, e.file
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

/// One cell-data array of a VTP.
pub struct CellArray<'a> {
    /// Field name.
    pub name: &'a str,
    /// Values, one per line.
    pub values: Vec<f64>,
}

/// Builds the bytes of a VTP file of straight lines `(a, b)` with
/// per-line data (valid when empty).
pub fn vtp_lines_bytes(lines: &[([f64; 3], [f64; 3])], arrays: &[CellArray<'_>]) -> Vec<u8> {
    let n = lines.len();
    let mut header = String::new();
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    let mut offset = 0usize;
    let mut push = |blob: Vec<u8>, blobs: &mut Vec<Vec<u8>>| {
        let at = offset;
        offset += 8 + blob.len();
        blobs.push(blob);
        at
    };
    header.push_str("<?xml version=\"1.0\"?>\n");
    header.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n",
    );
    let _ = writeln!(header, "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{n}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">", 2 * n);
    header.push_str("<CellData>\n");
    for a in arrays {
        let at = push(a.values.iter().flat_map(|x| x.to_le_bytes()).collect(), &mut blobs);
        let _ = writeln!(
            header,
            "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"1\" format=\"appended\" offset=\"{at}\"/>",
            a.name
        );
    }
    header.push_str("</CellData>\n<Points>\n");
    let at = push(
        lines
            .iter()
            .flat_map(|(a, b)| {
                a.iter()
                    .chain(b.iter())
                    .flat_map(|x| x.to_le_bytes())
                    .collect::<Vec<u8>>()
            })
            .collect(),
        &mut blobs,
    );
    let _ = writeln!(
        header,
        "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{at}\"/>"
    );
    header.push_str("</Points>\n<Lines>\n");
    let at = push((0..2 * n as i64).flat_map(i64::to_le_bytes).collect(), &mut blobs);
    let _ = writeln!(
        header,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{at}\"/>"
    );
    let at = push((1..=n as i64).flat_map(|k| (2 * k).to_le_bytes()).collect(), &mut blobs);
    let _ = writeln!(
        header,
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{at}\"/>"
    );
    header.push_str("</Lines>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_");
    let mut bytes = header.into_bytes();
    for b in blobs {
        bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&b);
    }
    bytes.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    bytes
}
