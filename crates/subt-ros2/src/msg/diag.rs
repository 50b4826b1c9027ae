//! `diagnostic_msgs` and `visualization_msgs` types, fields in the order of their `.msg`
//! files. `visualization_msgs/Marker` gained texture and mesh-file fields in Iron: Humble
//! has [`MarkerHumble`], Iron and later (Jazzy) [`MarkerJazzy`].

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

/// `visualization_msgs/Marker` as Humble has it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerHumble {
    /// Header.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape: 0 arrow, 1 cube, 2 sphere, 3 cylinder, 4 line strip, 5 line list, 9 text.
    pub r#type: i32,
    /// 0 add/modify, 2 delete, 3 delete all.
    pub action: i32,
    /// Pose.
    pub pose: Pose,
    /// Scale [m].
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// Lifetime (0: forever).
    pub lifetime: Duration,
    /// Re-transform every frame.
    pub frame_locked: bool,
    /// Points (line and list types).
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRgba>,
    /// Text (text type).
    pub text: String,
    /// Mesh resource.
    pub mesh_resource: String,
    /// Use the mesh's materials.
    pub mesh_use_embedded_materials: bool,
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

/// `visualization_msgs/Marker` as Iron and later (Jazzy) have it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerJazzy {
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

impl From<MarkerHumble> for MarkerJazzy {
    fn from(m: MarkerHumble) -> Self {
        MarkerJazzy {
            header: m.header,
            ns: m.ns,
            id: m.id,
            r#type: m.r#type,
            action: m.action,
            pose: m.pose,
            scale: m.scale,
            color: m.color,
            lifetime: m.lifetime,
            frame_locked: m.frame_locked,
            points: m.points,
            colors: m.colors,
            text: m.text,
            mesh_resource: m.mesh_resource,
            mesh_use_embedded_materials: m.mesh_use_embedded_materials,
            ..MarkerJazzy::default()
        }
    }
}

/// `visualization_msgs/MarkerArray` over either layout.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray<M> {
    /// The markers.
    pub markers: Vec<M>,
}
