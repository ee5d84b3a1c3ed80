//! VTK XML writers: particles as an UnstructuredGrid of vertices, crack
//! pieces as PolyData lines, both with appended raw little-endian binary
//! arrays (UInt64 headers), and the PVD collection.

use std::fmt::Write as _;

/// One point-data array.
pub struct Array<'a> {
    /// Field name.
    pub name: &'a str,
    /// Components per point (1, 3 or 9).
    pub components: usize,
    /// Values, `components` per point.
    pub values: Vec<f64>,
}

/// An XML header with `DataArray` tags pointing into one appended block.
struct Appended {
    header: String,
    blobs: Vec<Vec<u8>>,
    offset: usize,
}

impl Appended {
    fn new(kind: &str) -> Self {
        let mut header = String::from("<?xml version=\"1.0\"?>\n");
        let _ = writeln!(
            header,
            "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<{kind}>"
        );
        Appended {
            header,
            blobs: Vec::new(),
            offset: 0,
        }
    }

    fn text(&mut self, s: &str) {
        self.header.push_str(s);
    }

    /// A `DataArray` tag of `ty` (Float64, Int64, UInt8) with its bytes.
    fn array(&mut self, ty: &str, name: &str, components: usize, bytes: Vec<u8>) {
        let _ = writeln!(
            self.header,
            "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{}\"/>",
            self.offset
        );
        self.offset += 8 + bytes.len();
        self.blobs.push(bytes);
    }

    fn f64s(&mut self, name: &str, components: usize, v: impl Iterator<Item = f64>) {
        self.array("Float64", name, components, v.flat_map(f64::to_le_bytes).collect());
    }

    fn i64s(&mut self, name: &str, v: impl Iterator<Item = i64>) {
        self.array("Int64", name, 1, v.flat_map(i64::to_le_bytes).collect());
    }

    fn finish(mut self, kind: &str) -> Vec<u8> {
        let _ = write!(self.header, "</Piece>\n</{kind}>\n<AppendedData encoding=\"raw\">\n_");
        let mut bytes = self.header.into_bytes();
        for b in self.blobs {
            bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
            bytes.extend_from_slice(&b);
        }
        bytes.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
        bytes
    }
}

/// Builds the bytes of a VTU file of `points` (x, y, z per point) with
/// one vertex cell per point and the given point arrays.
pub fn vtu_bytes(points: &[[f64; 3]], arrays: &[Array<'_>]) -> Vec<u8> {
    let n = points.len();
    let mut w = Appended::new("UnstructuredGrid");
    w.text(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n<PointData>\n"
    ));
    for a in arrays {
        debug_assert_eq!(a.values.len(), a.components * n);
        w.f64s(a.name, a.components, a.values.iter().copied());
    }
    w.text("</PointData>\n<Points>\n");
    w.f64s("Points", 3, points.iter().flatten().copied());
    w.text("</Points>\n<Cells>\n");
    w.i64s("connectivity", 0..n as i64);
    w.i64s("offsets", 1..=n as i64);
    w.array("UInt8", "types", 1, vec![1u8; n]); // VTK_VERTEX
    w.text("</Cells>\n");
    w.finish("UnstructuredGrid")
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
    let mut w = Appended::new("PolyData");
    w.text(&format!(
        "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{n}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<CellData>\n",
        2 * n
    ));
    for a in arrays {
        w.f64s(a.name, 1, a.values.iter().copied());
    }
    w.text("</CellData>\n<Points>\n");
    w.f64s(
        "Points",
        3,
        lines
            .iter()
            .flat_map(|(a, b)| a.iter().chain(b.iter()).copied().collect::<Vec<f64>>()),
    );
    w.text("</Points>\n<Lines>\n");
    w.i64s("connectivity", 0..2 * n as i64);
    w.i64s("offsets", (1..=n as i64).map(|k| 2 * k));
    w.text("</Lines>\n");
    w.finish("PolyData")
}

/// One entry of a PVD collection.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PvdEntry {
    /// Simulated time (s).
    pub time: f64,
    /// Part (0 particles; later parts for cracks).
    pub part: usize,
    /// File name relative to the PVD.
    pub file: String,
}

/// The bytes of a PVD collection.
pub fn pvd_bytes(entries: &[PvdEntry]) -> Vec<u8> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for e in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:e}\" group=\"\" part=\"{}\" file=\"{}\"/>",
            e.time, e.part, e.file
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s.into_bytes()
}
