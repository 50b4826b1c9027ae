//! `diagnostic_msgs` and `visualization_msgs` types, fields in the order of their `.msg`
//! files (`Marker` has the same layout in Humble and Jazzy).

use serde::{Deserialize, Serialize};

use super::common::{ColorRgba, Duration, Header, Point, Pose, Vector3};

/// `diagnostic_msgs/KeyValue`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus` (`level` 0 OK, 1 WARN, 2 ERROR, 3 STALE).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// Level.
    pub level: u8,
    /// Name (`subt: navigator`).
    pub name: String,
    /// Summary.
    pub message: String,
    /// Hardware id.
    pub hardware_id: String,
    /// Values.
    pub values: Vec<KeyValue>,
}

/// DiagnosticStatus level OK.
pub const DIAG_OK: u8 = 0;
/// DiagnosticStatus level WARN.
pub const DIAG_WARN: u8 = 1;
/// DiagnosticStatus level ERROR.
pub const DIAG_ERROR: u8 = 2;

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Header.
    pub header: Header,
    /// One status per component.
    pub status: Vec<DiagnosticStatus>,
}

/// `sensor_msgs/CompressedImage` (a Marker's texture; always empty here).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Header.
    pub header: Header,
    /// Format.
    pub format: String,
    /// Data.
    pub data: Vec<u8>,
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/MeshFile`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// Data.
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker` (Humble, Iron, Jazzy: the texture and mesh-file fields came
/// in Humble).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Header.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape.
    pub r#type: i32,
    /// Action.
    pub action: i32,
    /// Pose.
    pub pose: Pose,
    /// Scale [m].
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// Lifetime.
    pub lifetime: Duration,
    /// Re-transform every frame.
    pub frame_locked: bool,
    /// Points.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRgba>,
    /// Texture resource.
    pub texture_resource: String,
    /// Texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text.
    pub text: String,
    /// Mesh resource.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Use the mesh's materials.
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/MarkerArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
