//! The `ros2msg` schemas of the types `subt sim --mcap` writes: the `.msg` text of the type,
//! then each type it uses after a line of 80 `=` and `MSG: pkg/Type`, as rosbag2 stores
//! them (Foxglove and the Python `mcap-ros2-support` decoder parse them).

use crate::settings::Distro;

const SEP: &str = "================================================================================\n";

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const POSE: &str = "Point position\nQuaternion orientation\n";
const COLOR: &str = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n";

fn with_deps(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_string();
    for (name, text) in deps {
        s.push_str(SEP);
        s.push_str("MSG: ");
        s.push_str(name);
        s.push('\n');
        s.push_str(text);
    }
    s
}

/// `sensor_msgs/msg/LaserScan`.
pub fn laser_scan() -> String {
    with_deps(
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n",
        &[("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)],
    )
}

/// `sensor_msgs/msg/Range` of the distro.
pub fn range(distro: Distro) -> String {
    let mut main = "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\n".to_string();
    if distro == Distro::Jazzy {
        main.push_str("float32 variance\n");
    }
    with_deps(
        &main,
        &[("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)],
    )
}

/// `sensor_msgs/msg/Imu`.
pub fn imu() -> String {
    with_deps(
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Quaternion", QUATERNION),
            ("geometry_msgs/Vector3", VECTOR3),
        ],
    )
}

/// `mavros_msgs/msg/AttitudeTarget`.
pub fn attitude_target() -> String {
    with_deps(
        "uint8 IGNORE_ROLL_RATE=1\nuint8 IGNORE_PITCH_RATE=2\nuint8 IGNORE_YAW_RATE=4\nuint8 IGNORE_THRUST=64\nuint8 IGNORE_ATTITUDE=128\nstd_msgs/Header header\nuint8 type_mask\ngeometry_msgs/Quaternion orientation\ngeometry_msgs/Vector3 body_rate\nfloat32 thrust\n",
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Quaternion", QUATERNION),
            ("geometry_msgs/Vector3", VECTOR3),
        ],
    )
}

/// `visualization_msgs/msg/MarkerArray` (the same in Humble and Jazzy).
pub fn marker_array() -> String {
    let marker = "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nUVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n";
    with_deps(
        "Marker[] markers\n",
        &[
            ("visualization_msgs/Marker", marker),
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Pose", POSE),
            ("geometry_msgs/Point", POINT),
            ("geometry_msgs/Quaternion", QUATERNION),
            ("geometry_msgs/Vector3", VECTOR3),
            ("std_msgs/ColorRGBA", COLOR),
            ("builtin_interfaces/Duration", TIME),
            (
                "sensor_msgs/CompressedImage",
                "std_msgs/Header header\nstring format\nuint8[] data\n",
            ),
            ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
            ("visualization_msgs/MeshFile", "string filename\nuint8[] data\n"),
        ],
    )
}

/// `tf2_msgs/msg/TFMessage`.
pub fn tf_message() -> String {
    with_deps(
        "geometry_msgs/TransformStamped[] transforms\n",
        &[
            (
                "geometry_msgs/TransformStamped",
                "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
            ),
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            (
                "geometry_msgs/Transform",
                "Vector3 translation\nQuaternion rotation\n",
            ),
            ("geometry_msgs/Vector3", VECTOR3),
            ("geometry_msgs/Quaternion", QUATERNION),
        ],
    )
}

/// `nav_msgs/msg/Path`.
pub fn path() -> String {
    with_deps(
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/PoseStamped", "std_msgs/Header header\nPose pose\n"),
            ("geometry_msgs/Pose", POSE),
            ("geometry_msgs/Point", POINT),
            ("geometry_msgs/Quaternion", QUATERNION),
        ],
    )
}
