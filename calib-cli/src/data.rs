//! The measurement CSV reader.
//!
//! A header row names the columns; joint and position columns are picked by name. The reader
//! takes what laser-tracker exports look like in practice:
//!
//! - delimiter detected from the header: `;` if it has one, else a tab, else `,`;
//! - with a `;` or tab delimiter a decimal comma is accepted (`0,365` is 0.365);
//! - CRLF line ends, a UTF-8 byte-order mark, NUL bytes anywhere (dropped), bytes that are not
//!   UTF-8 in columns that are not used (such a file is read as Latin-1, one character per
//!   byte, so that a writer of the same file gives them back) and blank lines (only white
//!   space);
//! - double-quoted cells, split by the `csv` crate: a quote opens a cell only as its first
//!   character, `""` inside is one quote, and the delimiter and line breaks inside are part of
//!   the cell. A row's line in messages is the line where its record starts; a quote that is
//!   not closed by the end of the file is an error at its line and column. Records end at
//!   `\n` (with a `\r` before it taken off);
//! - a row with more or fewer cells than the header is an error naming its line;
//! - numbers in Rust/C syntax (`-2,78E-05` with a decimal comma); NaN, infinities, empty and
//!   non-numeric cells in a used column are errors naming file, line and column.
//!
//! Checks on the values: a joint value outside the model's limits is a warning (the robot was
//! there, the limits in the file may be conservative). A row whose joint values *and* measured
//! position repeat an earlier row exactly is an error (an export or copy mistake: it would count
//! twice and leak between cross-validation folds); repeated joint values with a different
//! measurement are a warning (a repeat measurement, kept).
//!
//! What a row measures ([`Measurements`]; [`crate::analysis::samples_of`] turns rows into the
//! library's samples, the one place that does):
//!
//! - **targets**: `--position X,Y,Z` once per measured point (a plate of reflectors): a row
//!   with K targets is K consecutive samples with the same joint values, target 1 first. Their
//!   nominal points in the tool frame are the model's `targets` (from one `--tool` per target
//!   in `identify`, stored in the model file). A row is one pose: train / held-out splits and
//!   cross-validation folds never separate its targets. A missing or empty target cell is an
//!   error at its line and column, like any used cell;
//! - **orientation** (full-pose data, `--orientation COLS --orientation-format FORMAT`): the
//!   measured rotation of the tool frame, which belongs to target 1 (the tool frame's own
//!   orientation; the other targets are points of that frame, their offsets in its axes, as
//!   the identification holds them fixed in the frame whose orientation it fits). Formats in
//!   [`OrientationFormat`]; a quaternion whose norm is off 1 by more than 1e-3 is an error at
//!   the row's first orientation column. The weight of a row's rotation error is a number of
//!   mm per rad: one for every row (`--rotation-weight`), or per row
//!   `sigma_position_mm / sigma_rotation_rad` from standard deviation columns
//!   (`--position-std` with `--orientation-std`, the latter in degrees for the `-deg` formats,
//!   else in rad), which weighs position and orientation rows by their variances. A standard
//!   deviation that is not above 0 is an error at its cell.

use std::collections::HashMap;
use std::path::Path;

use calib::JointKind;
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, warn};

/// Unit of revolute joint values in a CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub(crate) enum JointUnit {
    /// Radians.
    #[default]
    Rad,
    /// Degrees.
    Deg,
}

/// Unit of lengths (positions, prismatic joint values) in a CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub(crate) enum LengthUnit {
    /// Millimetres.
    #[default]
    Mm,
    /// Metres.
    M,
}

impl LengthUnit {
    /// Factor to mm.
    pub(crate) fn to_mm(self) -> f64 {
        match self {
            LengthUnit::Mm => 1.0,
            LengthUnit::M => 1000.0,
        }
    }
}

/// How to read a measurement file (the `--joints`, `--position`, `--joint-unit`,
/// `--length-unit` options).
#[derive(Clone, Debug, Default, clap::Args)]
pub(crate) struct CsvOptions {
    /// Joint columns, comma separated, joint 1 first. Default: the model's joint names if the
    /// header has all of them, else `q1,q2,...`.
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub(crate) joints: Option<Vec<String>>,
    /// Measured position columns `X,Y,Z`. Default: `x,y,z`, else
    /// `measurement_x,measurement_y,measurement_z`. Repeat it once per target for several
    /// measured points per pose (`--position x1,y1,z1 --position x2,y2,z2`, with one `--tool`
    /// per target in `identify`): each row gives one sample per target.
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub(crate) position: Option<Vec<String>>,
    /// Unit of revolute joint values in the file.
    #[arg(long, value_enum, default_value_t = JointUnit::Rad)]
    pub(crate) joint_unit: JointUnit,
    /// Unit of positions and prismatic joint values in the file.
    #[arg(long, value_enum, default_value_t = LengthUnit::Mm)]
    pub(crate) length_unit: LengthUnit,
}

/// `--orientation-format` values: how orientation columns give the tool frame's rotation `R`
/// in the measurement frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OrientationFormat {
    /// Unit quaternion `w,x,y,z` (4 columns; a norm off 1 by more than 1e-3 is an error).
    QuatWxyz,
    /// Roll, pitch, yaw in degrees, URDF convention: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    RpyDeg,
    /// Intrinsic x-y-z Euler angles `a,b,c` in degrees: `R = Rx(a) Ry(b) Rz(c)` (the
    /// `measurement_rx,_ry,_rz` of the IPA UR10 laser-tracker data).
    EulerXyzIntrinsicDeg,
    /// Rotation vector `x,y,z` (axis times angle, rad).
    Rotvec,
}

impl OrientationFormat {
    /// Number of columns.
    pub(crate) fn columns(self) -> usize {
        match self {
            OrientationFormat::QuatWxyz => 4,
            _ => 3,
        }
    }

    /// Factor from the unit of this format's standard deviations to rad (deg for the degree
    /// formats, rad for the others).
    pub(crate) fn std_to_rad(self) -> f64 {
        match self {
            OrientationFormat::RpyDeg | OrientationFormat::EulerXyzIntrinsicDeg => {
                1f64.to_radians()
            }
            _ => 1.0,
        }
    }

    /// The `--orientation-format` name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            OrientationFormat::QuatWxyz => "quat-wxyz",
            OrientationFormat::RpyDeg => "rpy-deg",
            OrientationFormat::EulerXyzIntrinsicDeg => "euler-xyz-intrinsic-deg",
            OrientationFormat::Rotvec => "rotvec",
        }
    }

    /// Default column names (what `simulate` writes).
    pub(crate) fn default_columns(self) -> &'static [&'static str] {
        match self {
            OrientationFormat::QuatWxyz => &["qw", "qx", "qy", "qz"],
            OrientationFormat::RpyDeg => &["roll", "pitch", "yaw"],
            OrientationFormat::EulerXyzIntrinsicDeg => &["rx", "ry", "rz"],
            OrientationFormat::Rotvec => &["rvx", "rvy", "rvz"],
        }
    }

    /// The rotation of the values `v` (`columns()` of them), or what is wrong with them.
    pub(crate) fn rotation(self, v: &[f64]) -> core::result::Result<Rotation3<f64>, String> {
        let d = |k: usize| v[k].to_radians();
        Ok(match self {
            OrientationFormat::QuatWxyz => {
                let q = Quaternion::new(v[0], v[1], v[2], v[3]);
                let n = q.norm();
                if n.is_nan() || (n - 1.0).abs() > 1e-3 {
                    return Err(format!(
                        "quaternion (w, x, y, z) has norm {n}, not 1 (tolerance 1e-3)"
                    ));
                }
                UnitQuaternion::from_quaternion(q).to_rotation_matrix()
            }
            OrientationFormat::RpyDeg => Rotation3::from_euler_angles(d(0), d(1), d(2)),
            OrientationFormat::EulerXyzIntrinsicDeg => {
                Rotation3::from_axis_angle(&Vector3::x_axis(), d(0))
                    * Rotation3::from_axis_angle(&Vector3::y_axis(), d(1))
                    * Rotation3::from_axis_angle(&Vector3::z_axis(), d(2))
            }
            OrientationFormat::Rotvec => Rotation3::new(Vector3::new(v[0], v[1], v[2])),
        })
    }

    /// The values of `r` in this format (inverse of [`rotation`](Self::rotation)).
    pub(crate) fn values(self, r: &Rotation3<f64>) -> Vec<f64> {
        match self {
            OrientationFormat::QuatWxyz => {
                let q = UnitQuaternion::from_rotation_matrix(r);
                let q = if q.w < 0.0 {
                    -q.into_inner()
                } else {
                    q.into_inner()
                };
                vec![q.w, q.i, q.j, q.k]
            }
            OrientationFormat::RpyDeg => {
                let (a, b, c) = r.euler_angles();
                vec![a.to_degrees(), b.to_degrees(), c.to_degrees()]
            }
            OrientationFormat::EulerXyzIntrinsicDeg => {
                // R = Rx(a) Ry(b) Rz(c): R[0][2] = sin b, R[1][2] = -sin a cos b,
                // R[2][2] = cos a cos b, R[0][1] = -cos b sin c, R[0][0] = cos b cos c.
                let m = r.matrix();
                let b = m[(0, 2)].clamp(-1.0, 1.0).asin();
                let a = (-m[(1, 2)]).atan2(m[(2, 2)]);
                let c = (-m[(0, 1)]).atan2(m[(0, 0)]);
                vec![a.to_degrees(), b.to_degrees(), c.to_degrees()]
            }
            OrientationFormat::Rotvec => {
                let v = r.scaled_axis();
                vec![v.x, v.y, v.z]
            }
        }
    }
}

/// Orientation columns of full-pose data (`--orientation`, `--orientation-format`), for the
/// commands that read measurements.
#[derive(Clone, Debug, Default, clap::Args)]
pub(crate) struct OrientationColumns {
    /// Measured orientation columns of the tool frame (full-pose data, e.g. a 6-DoF probe):
    /// 4 for quat-wxyz, else 3. The orientation belongs to the first target (the tool frame;
    /// the other targets are points of the measured frame, their --tool offsets from the
    /// first in its axes). `identify` registers the probe's mounting rotation (see --base)
    /// and weighs rotation errors by --rotation-weight or --orientation-std.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "COLS",
        requires = "orientation_format"
    )]
    pub(crate) orientation: Option<Vec<String>>,
    /// How the --orientation columns give the rotation.
    #[arg(long, value_enum, value_name = "FORMAT", requires = "orientation")]
    pub(crate) orientation_format: Option<OrientationFormat>,
}

impl OrientationColumns {
    /// How to read these columns, with `std` columns and `mm_per_rad` for the rows without
    /// them; `None` without `--orientation`.
    pub(crate) fn spec<'a>(
        &'a self,
        std: Option<&'a [String]>,
        mm_per_rad: f64,
    ) -> Option<OrientationSpec<'a>> {
        match (&self.orientation, self.orientation_format) {
            (Some(columns), Some(format)) => Some(OrientationSpec {
                columns,
                format,
                std,
                mm_per_rad,
            }),
            _ => None,
        }
    }
}

/// How to read and weigh orientation columns.
#[derive(Clone, Debug)]
pub(crate) struct OrientationSpec<'a> {
    /// The columns.
    pub(crate) columns: &'a [String],
    /// Their format.
    pub(crate) format: OrientationFormat,
    /// Standard deviation columns (1 or 3, the format's angle unit), when given.
    pub(crate) std: Option<&'a [String]>,
    /// Millimetres per radian of every row without standard deviations.
    pub(crate) mm_per_rad: f64,
}

/// A CSV file split into header and cells.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    /// The file, for messages.
    pub(crate) path: String,
    /// Column names.
    pub(crate) header: Vec<String>,
    /// 1-based line number of the header (after any blank lines).
    pub(crate) header_line: usize,
    /// `(1-based line number, cells)` of each data row.
    pub(crate) rows: Vec<(usize, Vec<String>)>,
    /// The delimiter found.
    pub(crate) delimiter: char,
    /// Whether the header line ends in CRLF (writers of the same file keep it).
    pub(crate) crlf: bool,
    /// Whether the file is not UTF-8 and was read as Latin-1, one character per byte (writers
    /// of the same file write those bytes back: see [`Table::encode`]).
    pub(crate) latin1: bool,
}

impl Table {
    /// Reads and splits `path`.
    pub(crate) fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path)
            .map_err(|e| CliError::new(format!("{}: cannot read: {e}", path.display())))?;
        Self::parse(&path.display().to_string(), &bytes)
    }

    /// Splits the bytes of a CSV file (see the module docs for what is accepted).
    pub(crate) fn parse(name: &str, bytes: &[u8]) -> Result<Self> {
        let cleaned: Vec<u8> = bytes.iter().copied().filter(|&b| b != 0).collect();
        // Not UTF-8 (an export in a Windows code page, say): read as Latin-1, which keeps every
        // byte, so that `Table::encode` writes the other columns back unchanged.
        let (text, latin1) = match String::from_utf8(cleaned) {
            Ok(t) => (t, false),
            Err(e) => {
                // A UTF-8 byte-order mark is still one (the rest has other bytes).
                let b = e.into_bytes();
                let b = b.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&b);
                (b.iter().map(|&b| char::from(b)).collect(), true)
            }
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        let first = text.split('\n').find(|l| !l.trim().is_empty());
        let crlf = first.is_some_and(|l| l.ends_with('\r'));
        let Some(hdr) = first else {
            return Err(CliError::new(format!("{name}: empty file (no header row)")));
        };
        let delimiter = if hdr.contains(';') {
            ';'
        } else if hdr.contains('\t') {
            '\t'
        } else {
            ','
        };
        let mut records = Records::new(name, text, delimiter);
        let Some((hline, cells)) = records.next_record(None)? else {
            return Err(CliError::new(format!("{name}: empty file (no header row)")));
        };
        let header: Vec<String> = cells.into_iter().map(|s| s.trim().to_owned()).collect();
        if let Some((j, k)) = first_repeat(&header) {
            return Err(CliError::new(format!(
                "{name}: line {hline}: columns {} and {} have the same name `{}`",
                j + 1,
                k + 1,
                header[k]
            )));
        }
        let mut rows = Vec::new();
        while let Some((line, cells)) = records.next_record(Some(&header))? {
            if cells.len() != header.len() {
                return Err(CliError::new(format!(
                    "{name}: line {line}: {}, the header has {}",
                    count(cells.len(), "cell", "cells"),
                    count(header.len(), "column", "columns")
                )));
            }
            rows.push((line, cells));
        }
        Ok(Table {
            path: name.to_owned(),
            header,
            header_line: hline,
            rows,
            delimiter,
            crlf,
            latin1,
        })
    }

    /// The bytes of `text` (lines ending in `\n`) as a file like this one: its line ends, and
    /// its encoding (Latin-1 characters back to their bytes).
    pub(crate) fn encode(&self, text: &str) -> Vec<u8> {
        let text = if self.crlf {
            text.replace('\n', "\r\n")
        } else {
            text.to_owned()
        };
        if self.latin1 {
            // Every character came from one byte, except those the writer added (ASCII).
            text.chars()
                .map(|c| u8::try_from(u32::from(c)).unwrap_or(b'?'))
                .collect()
        } else {
            text.into_bytes()
        }
    }

    /// Index of column `name`.
    pub(crate) fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Indices of the named columns, or an error naming the first one missing or named twice
    /// (two joints read from one column would be written back into it).
    pub(crate) fn columns(&self, names: &[String], option: &str) -> Result<Vec<usize>> {
        if let Some((first, k)) = first_repeat(names) {
            return Err(CliError::new(format!(
                "{option}: column `{}` is named twice (entries {} and {})",
                names[k],
                first + 1,
                k + 1
            )));
        }
        names
            .iter()
            .map(|n| {
                self.column(n).ok_or_else(|| {
                    CliError::new(format!(
                        "{}: line {}: no column `{n}` (choose columns with {option}; the header has: {})",
                        self.path,
                        self.header_line,
                        self.header.join(", ")
                    ))
                })
            })
            .collect()
    }

    /// The number in row `r`, column `c`, with the decimal comma rule of the delimiter.
    pub(crate) fn number(&self, r: usize, c: usize) -> Result<f64> {
        let (line, cells) = &self.rows[r];
        let cell = cells[c].trim();
        let at = || {
            format!(
                "{}: line {line}, column {} (`{}`)",
                self.path,
                c + 1,
                self.header[c]
            )
        };
        if cell.is_empty() {
            return Err(CliError::new(format!("{}: empty cell", at())));
        }
        let owned;
        let s = if self.delimiter != ',' && cell.contains(',') {
            if cell.contains('.') {
                return Err(CliError::new(format!(
                    "{}: not a number: `{cell}` (both `,` and `.`)",
                    at()
                )));
            }
            owned = cell.replace(',', ".");
            owned.as_str()
        } else {
            cell
        };
        // Rust's parser takes "inf" and "NaN": those are rejected below, with their own message.
        let v: f64 = s
            .parse()
            .map_err(|_| CliError::new(format!("{}: not a number: `{cell}`", at())))?;
        if v.is_nan() {
            return Err(CliError::new(format!("{}: NaN is not a measurement", at())));
        }
        if !v.is_finite() {
            return Err(CliError::new(format!("{}: infinite value `{cell}`", at())));
        }
        Ok(v)
    }
}

/// The records of a CSV text ([`csv::Reader`] with the delimiter found): quoted cells may hold
/// the delimiter, `""` for a quote and line breaks. Records are split at `\n` only (a `\r`
/// before it is taken off the last cell, a `\r` elsewhere is kept), as lines were before.
struct Records<'a> {
    /// The file, for messages.
    name: &'a str,
    /// The text (after the byte-order mark).
    text: &'a str,
    /// The delimiter, as a byte.
    delimiter: u8,
    reader: csv::Reader<&'a [u8]>,
    record: csv::ByteRecord,
}

impl<'a> Records<'a> {
    fn new(name: &'a str, text: &'a str, delimiter: char) -> Self {
        // `;`, tab or `,`: one byte.
        let delimiter = u8::try_from(delimiter).unwrap_or(b',');
        let reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(delimiter)
            .quoting(true)
            .quote(b'"')
            .double_quote(true)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_reader(text.as_bytes());
        Records {
            name,
            text,
            delimiter,
            reader,
            record: csv::ByteRecord::new(),
        }
    }

    /// The next record that is not blank (only white space): `(1-based line where it starts,
    /// cells)`, or `None` at the end. A quote that is not closed is an error at its line and
    /// column (`header`, when known, names the column).
    fn next_record(&mut self, header: Option<&[String]>) -> Result<Option<(usize, Vec<String>)>> {
        loop {
            let start = self.reader.position().clone();
            let more = self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(|e| CliError::new(format!("{}: {e}", self.name)))?;
            if !more {
                return Ok(None);
            }
            let end = self.reader.position().byte();
            // The reader stops after ASCII bytes (`\n`) or at the end: these are char
            // boundaries.
            let span = self
                .text
                .get(start.byte() as usize..end as usize)
                .unwrap_or_default();
            let line0 = start.line() as usize;
            if let Some((dl, c)) = open_quote(span.as_bytes(), self.delimiter) {
                let column = match header.and_then(|h| h.get(c - 1)) {
                    Some(h) => format!("column {c} (`{h}`)"),
                    None => format!("column {c}"),
                };
                return Err(CliError::new(format!(
                    "{}: line {}, {column}: the quote that opens this cell is not closed",
                    self.name,
                    line0 + dl
                )));
            }
            if span.trim().is_empty() {
                continue;
            }
            // The reader's position is where the previous record ended: the empty lines it
            // skipped before this one count.
            let line = line0 + (span.len() - span.trim_start_matches('\n').len());
            let mut cells: Vec<String> = self
                .record
                .iter()
                .map(|c| String::from_utf8_lossy(c).into_owned())
                .collect();
            let body = span.strip_suffix('\n').unwrap_or(span);
            if body.ends_with('\r') {
                if let Some(last) = cells.last_mut() {
                    if last.ends_with('\r') {
                        last.pop();
                    }
                }
            }
            return Ok(Some((line, cells)));
        }
    }
}

/// Where `record` (the text of one record) opens a quote that it does not close: `(lines
/// after the record's start, 1-based column)`. Quotes are read as [`csv::Reader`] does: a
/// quote opens a cell only as its first character, `""` inside is one quote.
fn open_quote(record: &[u8], delimiter: u8) -> Option<(usize, usize)> {
    let (mut line, mut column) = (0, 1);
    let (mut cell_start, mut quoted, mut opened) = (true, false, (0, 1));
    let mut i = 0;
    while i < record.len() {
        let b = record[i];
        if quoted {
            if b == b'"' {
                if record.get(i + 1) == Some(&b'"') {
                    i += 1;
                } else {
                    quoted = false;
                }
            }
        } else if cell_start && b == b'"' {
            quoted = true;
            opened = (line, column);
        }
        if b == b'\n' {
            line += 1;
        }
        if !quoted {
            cell_start = b == delimiter || b == b'\n';
            if b == delimiter {
                column += 1;
            } else if b == b'\n' {
                column = 1;
            }
        }
        i += 1;
    }
    quoted.then_some(opened)
}

/// Joint values and measured positions, in mm and rad.
#[derive(Debug, Clone)]
pub(crate) struct Measurements {
    /// The file, for messages.
    pub(crate) path: String,
    /// Joint values per row (rad, or mm for prismatic joints).
    pub(crate) q: Vec<Vec<f64>>,
    /// Measured tool position per row (mm), when position columns were read.
    pub(crate) p: Vec<[f64; 3]>,
    /// Index of each joint column in the table (empty for derived sets).
    pub(crate) joint_columns: Vec<usize>,
    /// 1-based line of each row in the file (empty for derived sets).
    pub(crate) lines: Vec<usize>,
    /// Relative weight of each row's position (mean 1), from its standard deviations
    /// ([`read_weighted`]); empty when every row weighs the same.
    pub(crate) weights: Vec<f64>,
    /// Measured positions of the targets after the first, per row (`more[r][k - 2]` is target
    /// `k` of row `r`); empty with one target.
    pub(crate) more: Vec<Vec<[f64; 3]>>,
    /// Measured orientation of the tool frame per row (full-pose data); empty without.
    pub(crate) rotations: Vec<Rotation3<f64>>,
    /// Millimetres per radian of each row's orientation (empty without orientations).
    pub(crate) mm_per_rad: Vec<f64>,
}

impl Measurements {
    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.q.len()
    }

    /// Targets per row (1 for the tool point alone).
    pub(crate) fn targets(&self) -> usize {
        1 + self.more.first().map_or(0, Vec::len)
    }

    /// Whether the rows have orientations.
    pub(crate) fn has_orientation(&self) -> bool {
        !self.rotations.is_empty()
    }

    /// The rows `rows`, in that order (lines and weights with them; weights not rescaled).
    pub(crate) fn subset(&self, rows: &[usize]) -> Self {
        let pick = |v: &[f64]| -> Vec<f64> {
            if v.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&r| v[r]).collect()
            }
        };
        Measurements {
            path: self.path.clone(),
            q: rows.iter().map(|&r| self.q[r].clone()).collect(),
            p: rows.iter().map(|&r| self.p[r]).collect(),
            joint_columns: self.joint_columns.clone(),
            lines: if self.lines.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&r| self.lines[r]).collect()
            },
            weights: pick(&self.weights),
            more: if self.more.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&r| self.more[r].clone()).collect()
            },
            rotations: if self.rotations.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&r| self.rotations[r]).collect()
            },
            mm_per_rad: pick(&self.mm_per_rad),
        }
    }

    /// `(row, 1-based target)` of sample `i` of [`crate::analysis::samples_of`].
    pub(crate) fn sample_row(&self, i: usize) -> (usize, usize) {
        let k = self.targets();
        (i / k, i % k + 1)
    }

    /// `line L` of sample `i`, with `, target T` when there are several targets.
    pub(crate) fn sample_line(&self, i: usize) -> String {
        let (r, t) = self.sample_row(i);
        let line = self.lines.get(r).copied().unwrap_or(0);
        if self.targets() > 1 {
            format!("line {line}, target {t}")
        } else {
            format!("line {line}")
        }
    }
}

fn default_joint_columns(model: &RobotModel, table: &Table) -> Vec<String> {
    let names: Option<Vec<String>> = model.joint_names.iter().cloned().collect();
    if let Some(names) = names {
        if names.iter().all(|n| table.column(n).is_some()) {
            return names;
        }
    }
    (1..=model.dof()).map(|i| format!("q{i}")).collect()
}

fn default_position_columns(table: &Table) -> Vec<String> {
    let plain: Vec<String> = ["x", "y", "z"].map(String::from).to_vec();
    if plain.iter().all(|n| table.column(n).is_some()) {
        plain
    } else {
        ["measurement_x", "measurement_y", "measurement_z"]
            .map(String::from)
            .to_vec()
    }
}

/// The joint columns (and the position columns of every target when `with_position`) of an
/// already split table, for `model`, converted to mm and rad, with the checks of the module
/// docs.
pub(crate) fn from_table(
    table: Table,
    model: &RobotModel,
    opts: &CsvOptions,
    with_position: bool,
) -> Result<Measurements> {
    let jnames = opts
        .joints
        .clone()
        .unwrap_or_else(|| default_joint_columns(model, &table));
    if jnames.len() != model.dof() {
        return Err(CliError::new(format!(
            "--joints names {}, the model has {}",
            count(jnames.len(), "column", "columns"),
            count(model.dof(), "joint", "joints")
        )));
    }
    let jcols = table.columns(&jnames, "--joints")?;
    let pcols = if with_position {
        let pnames = opts
            .position
            .clone()
            .unwrap_or_else(|| default_position_columns(&table));
        if pnames.is_empty() || pnames.len() % 3 != 0 {
            return Err(CliError::new(format!(
                "--position needs 3 columns (x, y, z), got {}",
                pnames.len()
            )));
        }
        let targets = pnames.len() / 3;
        if targets > 1 && model.targets.len() != targets {
            return Err(CliError::new(format!(
                "--position gives {targets} targets, the model has {} (one --tool per target in `identify`; the model file's `targets` in `evaluate`)",
                if model.targets.is_empty() { "only the tool point".to_owned() } else { count(model.targets.len(), "target", "targets") }
            )));
        }
        table.columns(&pnames, "--position")?
    } else {
        Vec::new()
    };
    let ang = match opts.joint_unit {
        JointUnit::Rad => 1.0,
        JointUnit::Deg => 1f64.to_radians(),
    };
    let len = opts.length_unit.to_mm();
    let mut q = Vec::with_capacity(table.rows.len());
    let mut p = Vec::with_capacity(table.rows.len());
    let mut more = Vec::new();
    let mut lines = Vec::with_capacity(table.rows.len());
    let mut outside = (0usize, None::<String>);
    for r in 0..table.rows.len() {
        let line = table.rows[r].0;
        let mut qr = Vec::with_capacity(jcols.len());
        for (j, &c) in jcols.iter().enumerate() {
            let joint = &model.joints[j];
            let scale = if joint.kind == JointKind::Prismatic {
                len
            } else {
                ang
            };
            let v = scaled(&table, r, c, scale)?;
            if (v < joint.limits[0] - 1e-9 || v > joint.limits[1] + 1e-9) && outside.1.is_none() {
                outside.1 = Some(format!(
                    "{}: line {line}, column {} (`{}`): joint {} value outside its limits",
                    table.path,
                    c + 1,
                    table.header[c],
                    j + 1
                ));
            }
            if v < joint.limits[0] - 1e-9 || v > joint.limits[1] + 1e-9 {
                outside.0 += 1;
            }
            qr.push(v);
        }
        if with_position {
            let mut points = Vec::with_capacity(pcols.len() / 3);
            for cols in pcols.chunks(3) {
                let mut pr = [0.0; 3];
                for (k, &c) in cols.iter().enumerate() {
                    pr[k] = scaled(&table, r, c, len)?;
                }
                points.push(pr);
            }
            p.push(points[0]);
            if points.len() > 1 {
                more.push(points.split_off(1));
            }
        }
        q.push(qr);
        lines.push(line);
    }
    if table.rows.is_empty() {
        return Err(CliError::new(format!("{}: no data rows", table.path)));
    }
    if let (n, Some(first)) = outside {
        let hint = (opts.joint_unit == JointUnit::Rad)
            .then(|| crate::hints::joint_unit(model, &q, "--joint-unit deg"))
            .flatten()
            .map(|h| format!("; {h}"))
            .unwrap_or_default();
        warn(&format!(
            "{first} ({} outside the joint limits in this file){hint}",
            crate::output::count(n, "value", "values")
        ));
    }
    if with_position {
        // Measurements only: a trajectory may pass through the same joint values again.
        check_duplicates(&table.path, &q, &p, &lines)?;
    }
    Ok(Measurements {
        path: table.path.clone(),
        q,
        p,
        joint_columns: jcols,
        lines,
        weights: Vec::new(),
        more,
        rotations: Vec::new(),
        mm_per_rad: Vec::new(),
    })
}

/// The measurements of `path` (joints and positions, [`from_table`]), each row weighted by the inverse of its measurement variance
/// when `std_columns` names one column (the standard deviation per axis) or three (one per
/// axis: the row's variance is their mean square), in the file's length unit. The weights are
/// scaled to mean 1, so that RMS values and the robust sigma stay in mm for a row of average
/// weight. A standard deviation that is not a positive number is an error at its cell.
///
/// With `orientation`, each row also gets the measured rotation of the tool frame, and its
/// weight in mm per rad: `orientation.mm_per_rad`, or with orientation standard deviations
/// (which need position ones) `sigma_position_mm / sigma_rotation_rad` of the row, which
/// weighs both kinds of rows by their variances.
pub(crate) fn read_weighted(
    path: &Path,
    model: &RobotModel,
    opts: &CsvOptions,
    std_columns: Option<&[String]>,
    orientation: Option<&OrientationSpec<'_>>,
) -> Result<Measurements> {
    let table = Table::read(path)?;
    let len = opts.length_unit.to_mm();
    let position_sigma = match std_columns {
        Some(names) => Some(sums_of_squares(
            &table,
            names,
            "--position-std",
            len,
            (1.0, "mm"),
        )?),
        None => None,
    };
    let mut rotations = Vec::new();
    let mut mm_per_rad = Vec::new();
    if let Some(o) = orientation {
        let cols = table.columns(o.columns, "--orientation")?;
        if cols.len() != o.format.columns() {
            return Err(CliError::new(format!(
                "--orientation: --orientation-format {} needs {} columns, got {}",
                o.format.name(),
                o.format.columns(),
                cols.len()
            )));
        }
        for r in 0..table.rows.len() {
            let v = cols
                .iter()
                .map(|&c| table.number(r, c))
                .collect::<Result<Vec<f64>>>()?;
            let rot = o.format.rotation(&v).map_err(|e| {
                CliError::new(format!(
                    "{}: line {}, column {} (`{}`): {e}",
                    table.path,
                    table.rows[r].0,
                    cols[0] + 1,
                    table.header[cols[0]]
                ))
            })?;
            rotations.push(rot);
        }
        mm_per_rad = match (o.std, &position_sigma) {
            (Some(names), Some(sp)) => {
                let unit = if o.format.std_to_rad() == 1.0 {
                    "rad"
                } else {
                    "deg"
                };
                let scale = o.format.std_to_rad();
                let (sr, nr) =
                    sums_of_squares(&table, names, "--orientation-std", scale, (1.0 / scale, unit))?;
                let (sp, np) = sp;
                sp.iter()
                    .zip(&sr)
                    .map(|(p, r)| (p / np).sqrt() / (r / nr).sqrt())
                    .collect()
            }
            (Some(_), None) => {
                return Err(CliError::new(
                    "--orientation-std needs --position-std: the ratio of the two standard deviations weighs orientation rows against position rows",
                ))
            }
            (None, _) => vec![o.mm_per_rad; table.rows.len()],
        };
        if let Some(k) = mm_per_rad.iter().position(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(CliError::new(format!(
                "{}: line {}: the orientation weight is {} mm per rad (standard deviations too far apart for double precision)",
                table.path, table.rows[k].0, mm_per_rad[k]
            )));
        }
    }
    let mut meas = from_table(table, model, opts, true)?;
    meas.rotations = rotations;
    meas.mm_per_rad = mm_per_rad;
    let Some((sums, n)) = position_sigma else {
        return Ok(meas);
    };
    let inverse: Vec<f64> = sums.iter().map(|v| n / v).collect();
    let mean = inverse.iter().sum::<f64>() / inverse.len().max(1) as f64;
    meas.weights = inverse.iter().map(|w| w / mean).collect();
    if let Some(k) = meas
        .weights
        .iter()
        .position(|w| !w.is_finite() || *w <= 0.0)
    {
        return Err(CliError::new(format!(
            "{}: line {}: --position-std gives a weight of {} (standard deviations too far apart for double precision)",
            meas.path, meas.lines[k], meas.weights[k]
        )));
    }
    Ok(meas)
}

/// The sum of squares of each row's standard deviations from 1 column (the same on every
/// axis) or 3, times `scale` (to mm or rad), and the column count; a value that is not above
/// 0 is an error at its cell, written as `shown` times the value in mm or rad, in `unit`.
fn sums_of_squares(
    table: &Table,
    names: &[String],
    option: &str,
    scale: f64,
    (shown, unit): (f64, &str),
) -> Result<(Vec<f64>, f64)> {
    if names.len() != 1 && names.len() != 3 {
        return Err(CliError::new(format!(
            "{option} needs 1 column (the same for x, y, z) or 3 (x, y, z), got {}",
            names.len()
        )));
    }
    let cols = table.columns(names, option)?;
    let mut out = Vec::with_capacity(table.rows.len());
    for r in 0..table.rows.len() {
        let mut var = 0.0;
        for &c in &cols {
            let v = scaled(table, r, c, scale)?;
            if v.is_nan() || v <= 0.0 {
                return Err(CliError::new(format!(
                    "{}: line {}, column {} (`{}`): a standard deviation must be above 0 {unit}, got {}",
                    table.path,
                    table.rows[r].0,
                    c + 1,
                    table.header[c],
                    v * shown
                )));
            }
            var += v * v;
        }
        out.push(var);
    }
    Ok((out, cols.len() as f64))
}

/// The first name equal to an earlier one: `(earlier index, its index)`.
fn first_repeat(names: &[String]) -> Option<(usize, usize)> {
    names
        .iter()
        .enumerate()
        .find_map(|(k, n)| names[..k].iter().position(|o| o == n).map(|j| (j, k)))
}

/// The number in row `r`, column `c`, times `scale` (to mm or rad); an error naming the cell
/// when the product overflows (`1e306` m is no length in mm).
fn scaled(table: &Table, r: usize, c: usize, scale: f64) -> Result<f64> {
    let v = table.number(r, c)? * scale;
    if v.is_finite() {
        return Ok(v);
    }
    Err(CliError::new(format!(
        "{}: line {}, column {} (`{}`): too large: infinite in mm or rad",
        table.path,
        table.rows[r].0,
        c + 1,
        table.header[c]
    )))
}

fn check_duplicates(path: &str, q: &[Vec<f64>], p: &[[f64; 3]], lines: &[usize]) -> Result<()> {
    let key = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    let mut seen: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut repeats = (0usize, None::<String>);
    for r in 0..q.len() {
        if let Some(&first) = seen.get(&key(&q[r])) {
            if p[first] == p[r] {
                return Err(CliError::new(format!(
                    "{path}: line {}: duplicate of line {} (same joint values and position); remove one",
                    lines[r], lines[first]
                )));
            }
            repeats.0 += 1;
            if repeats.1.is_none() {
                repeats.1 = Some(format!(
                    "{path}: line {}: same joint values as line {}, another measurement (kept)",
                    lines[r], lines[first]
                ));
            }
        } else {
            seen.insert(key(&q[r]), r);
        }
    }
    if let (n, Some(first)) = repeats {
        warn(&format!(
            "{first} ({})",
            count(n, "repeated configuration", "repeated configurations")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_semicolon_decimal_comma_crlf_nul() {
        let t = Table::parse(
            "t.csv",
            b"\xef\xbb\xbfa;b\0;c\r\n1,5;-2,78E-05;x\r\n\r\n3;\"4,0\";y\r\n",
        )
        .unwrap();
        assert_eq!(t.header, ["a", "b", "c"]);
        assert_eq!(t.delimiter, ';');
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.number(0, 0).unwrap(), 1.5);
        assert_eq!(t.number(0, 1).unwrap(), -2.78e-5);
        assert_eq!(t.number(1, 1).unwrap(), 4.0);
        assert_eq!(t.rows[1].0, 4);
        let e = t.number(0, 2).unwrap_err().to_string();
        assert_eq!(e, "t.csv: line 2, column 3 (`c`): not a number: `x`");
    }

    #[test]
    fn keeps_line_ends_and_the_bytes_of_a_latin1_file() {
        // Latin-1 (`\xb0` is the degree sign) after a UTF-8 byte-order mark.
        let bytes = b"\xef\xbb\xbfq1 [\xb0];note\r\n1,5;M\xfcller\r\n";
        let t = Table::parse("t.csv", bytes).unwrap();
        assert!(t.latin1 && t.crlf);
        assert_eq!(t.header, ["q1 [\u{b0}]", "note"]);
        assert_eq!(t.number(0, 0).unwrap(), 1.5);
        let text = format!("{};{}\n", t.rows[0].1[0], t.rows[0].1[1]);
        assert_eq!(t.encode(&text), b"1,5;M\xfcller\r\n");
        // UTF-8 with LF: written as it came.
        let t = Table::parse("t.csv", "q1;note\n1;M\u{fc}ller\n".as_bytes()).unwrap();
        assert!(!t.latin1 && !t.crlf);
        assert_eq!(t.encode("M\u{fc}ller\n"), "M\u{fc}ller\n".as_bytes());
    }

    #[test]
    fn orientation_formats_read_back_what_they_write() {
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.5);
        for f in [
            OrientationFormat::QuatWxyz,
            OrientationFormat::RpyDeg,
            OrientationFormat::EulerXyzIntrinsicDeg,
            OrientationFormat::Rotvec,
        ] {
            let v = f.values(&r);
            assert_eq!(v.len(), f.columns());
            let back = f.rotation(&v).unwrap();
            assert!((back.matrix() - r.matrix()).norm() < 1e-12, "{f:?}");
        }
        // R = Rx(a) Ry(b) Rz(c), in degrees.
        let e = OrientationFormat::EulerXyzIntrinsicDeg
            .rotation(&[90.0, 0.0, 90.0])
            .unwrap();
        assert!((e * Vector3::x() - Vector3::z()).norm() < 1e-12);
        let e = OrientationFormat::QuatWxyz
            .rotation(&[1.01, 0.0, 0.0, 0.0])
            .unwrap_err();
        assert!(e.contains("norm 1.01"), "{e}");
    }

    #[test]
    fn rejects_nan_and_ragged_rows() {
        let t = Table::parse("t.csv", b"a,b\n1,NaN\n").unwrap();
        assert!(t.number(0, 1).unwrap_err().to_string().contains("NaN"));
        let e = Table::parse("t.csv", b"a,b\n1,2,3\n").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }

    #[test]
    fn quoted_cells_hold_line_breaks_delimiters_and_quotes() {
        // Each row's line is where its record starts, after a cell over two lines too.
        let t = Table::parse(
            "t.csv",
            b"a,b,c\n1,\"x\ny\",2\n3,\"p,q\",4\n\n5,\"say \"\"hi\"\"\",7\n",
        )
        .unwrap();
        assert_eq!(t.delimiter, ',');
        let lines: Vec<usize> = t.rows.iter().map(|(l, _)| *l).collect();
        assert_eq!(lines, [2, 4, 6]);
        assert_eq!(t.rows[0].1, ["1", "x\ny", "2"]);
        assert_eq!(t.rows[1].1, ["3", "p,q", "4"]);
        assert_eq!(t.rows[2].1, ["5", "say \"hi\"", "7"]);
        assert_eq!(t.number(2, 2).unwrap(), 7.0);
        // CRLF, `;` and a decimal comma: the line break inside the quotes is kept, the line
        // ends are not.
        let t = Table::parse("t.csv", b"a;b\r\n\"x\r\ny\";1,5\r\n\"2;0\";\"3,5\"\r\n").unwrap();
        assert!(t.crlf);
        assert_eq!(t.rows[0], (2, vec!["x\r\ny".to_owned(), "1,5".to_owned()]));
        assert_eq!(t.rows[1], (4, vec!["2;0".to_owned(), "3,5".to_owned()]));
        assert_eq!(t.number(0, 1).unwrap(), 1.5);
        assert_eq!(t.number(1, 1).unwrap(), 3.5);
        // A ragged row after a record over two lines: its own first line.
        let e = Table::parse("t.csv", b"a,b\n\"1\n\",2\n3\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 4: 1 cell, the header has 2 columns"
        );
    }

    #[test]
    fn reads_quoted_header_names() {
        let t = Table::parse("t.csv", b"\n\"q 1\";\"x;y\";\" z \"\n1;2;3\n").unwrap();
        assert_eq!(t.delimiter, ';');
        assert_eq!(t.header_line, 2);
        assert_eq!(t.header, ["q 1", "x;y", "z"]);
        assert_eq!(t.column("x;y"), Some(1));
        assert_eq!(
            t.rows[0],
            (3, vec!["1".to_owned(), "2".to_owned(), "3".to_owned()])
        );
    }

    #[test]
    fn an_unclosed_quote_is_an_error_at_its_line() {
        let e = Table::parse("t.csv", b"a,b\n1,2\n\n3,\"x\n4,5\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 4, column 2 (`b`): the quote that opens this cell is not closed"
        );
        // On a later line of a record, and in the header.
        let e = Table::parse("t.csv", b"a,b\n\"1\n\",\"2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 3, column 2 (`b`): the quote that opens this cell is not closed"
        );
        let e = Table::parse("t.csv", b"a,\"b\n1,2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 1, column 2: the quote that opens this cell is not closed"
        );
    }
}
