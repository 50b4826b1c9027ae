//! `subt sim --mcap`: the run also as `run.mcap`, a rosbag2 MCAP with ROS 2 messages
//! (`crates/subt-ros2/src/bag/`) that `ros2 bag play` and Foxglove open. A [`Recorder`] sits
//! in the closed loop's seam (`crates/subt-sim/src/runner/controller.rs`) around the
//! in-process navigator: it forwards every call unchanged (the flight is the same as without
//! `--mcap`) and records:
//!
//! | topic | type | what |
//! | --- | --- | --- |
//! | `/scan` | `sensor_msgs/LaserScan` | every scan as delivered |
//! | `/range/up`, `/range/down` | `sensor_msgs/Range` (Jazzy layout) | every reading |
//! | `/mavros/imu/data` | `sensor_msgs/Imu` | gyro and specific force, orientation = the true attitude |
//! | `/mavros/setpoint_raw/attitude` | `mavros_msgs/AttitudeTarget` | each step's command: yaw = true yaw + `r Ts`, thrust `T / g * 0.5` |
//! | `/subt/obstacles` | `visualization_msgs/MarkerArray` | the constraint planes at the measured distances, `d_s` |
//! | `/tf` | `tf2_msgs/TFMessage` | the true pose, `map` -> `base_link`, each step |
//! | `/subt/path` | `nav_msgs/Path` | the true path so far (4 Hz poses), once a second and at the end |
//!
//! Frames: `map` is the simulator's world (z up, yaw counter-clockwise: ENU-like), the body
//! is FLU; both as REP-103 wants them, so no conversion but the quaternion.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use anyhow::Context;
use subt_core::navigator::{StepInput, StepOutput};
use subt_onboard::OnboardSettings;
use subt_ros2::bag::{schemas, BagWriter, Channel};
use subt_ros2::convert::{attitude_target_msg, quaternion_from_rpy};
use subt_ros2::msg::{
    Header, Imu, LaserScan, MarkerArray, PathMsg, Pose, PoseStamped, RangeJazzy, TfMessage, Transform,
    TransformStamped, Vector3,
};
use subt_ros2::outputs::obstacle_markers;
use subt_ros2::Distro;
use subt_sim::runner::{ControlContext, Controller, InProcess, Scenario};
use subt_sim::sensors::{FlowSample, ImuSample, LidarScanSample, RangeSample};
use subt_sim::{Plant, PlantState};

/// Name of the bag in the run directory.
pub const RUN_MCAP: &str = "run.mcap";

struct Channels {
    scan: Channel,
    range_up: Channel,
    range_down: Channel,
    imu: Channel,
    attitude: Channel,
    obstacles: Channel,
    tf: Channel,
    path: Channel,
}

struct Bag {
    writer: BagWriter,
    ch: Channels,
    error: Option<anyhow::Error>,
    imu: Vec<ImuSample>,
    path: PathMsg,
    last_path_pose_s: f64,
    last_path_msg_s: f64,
}

impl Bag {
    fn put<M: serde::Serialize>(&mut self, ch: fn(&Channels) -> Channel, t_s: f64, m: &M) {
        if self.error.is_none() {
            if let Err(e) = self.writer.write(ch(&self.ch), t_s, m) {
                self.error = Some(e);
            }
        }
    }
}

/// The in-process navigator, recording the run into a rosbag2 MCAP.
pub struct Recorder {
    inner: InProcess,
    bag: RefCell<Option<Bag>>,
    partial: PathBuf,
    gravity_mps2: f64,
    hover_throttle: f64,
    d_s_m: f64,
}

fn pose_of(s: &PlantState) -> Pose {
    let p = s.position_world_m;
    Pose {
        position: Vector3::from_array(p),
        orientation: quaternion_from_rpy(s.roll_rad, s.pitch_rad, s.yaw_rad),
    }
}

fn range_msg(r: &RangeSample, frame: &str) -> RangeJazzy {
    RangeJazzy {
        header: Header::new(r.stamp_s, frame),
        radiation_type: 1,
        field_of_view: 0.05,
        min_range: r.reading.range_min_m as f32,
        max_range: r.reading.range_max_m as f32,
        range: r.reading.range_m as f32,
        variance: 0.0,
    }
}

impl Recorder {
    /// The navigator of `scenario`, recording into a staging file next to the run directory
    /// `out` (moved in by [`install`]).
    pub fn create(scenario: &Scenario, out: &Path) -> anyhow::Result<Self> {
        let inner = InProcess::new(scenario).context("setting up the navigator")?;
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
        let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("run");
        let partial = parent.join(format!(".{name}.{RUN_MCAP}.partial-{}", std::process::id()));
        let mut writer = BagWriter::create(&partial)?;
        let ch = Channels {
            scan: writer.channel::<LaserScan>("/scan", &schemas::laser_scan())?,
            range_up: writer.channel::<RangeJazzy>("/range/up", &schemas::range(Distro::Jazzy))?,
            range_down: writer.channel::<RangeJazzy>("/range/down", &schemas::range(Distro::Jazzy))?,
            imu: writer.channel::<Imu>("/mavros/imu/data", &schemas::imu())?,
            attitude: writer.channel::<subt_ros2::msg::AttitudeTarget>(
                "/mavros/setpoint_raw/attitude",
                &schemas::attitude_target(),
            )?,
            obstacles: writer.channel::<MarkerArray>("/subt/obstacles", &schemas::marker_array())?,
            tf: writer.channel::<TfMessage>("/tf", &schemas::tf_message())?,
            path: writer.channel::<PathMsg>("/subt/path", &schemas::path())?,
        };
        Ok(Recorder {
            inner,
            bag: RefCell::new(Some(Bag {
                writer,
                ch,
                error: None,
                imu: Vec::with_capacity(64),
                path: PathMsg {
                    header: Header::new(0.0, "map"),
                    poses: Vec::new(),
                },
                last_path_pose_s: f64::NEG_INFINITY,
                last_path_msg_s: f64::NEG_INFINITY,
            })),
            partial,
            gravity_mps2: scenario.controller.model.gravity_mps2,
            hover_throttle: OnboardSettings::default().hover_throttle,
            d_s_m: scenario.controller.navigator.safety_distance_m,
        })
    }

    fn with_bag(&self, f: impl FnOnce(&mut Bag)) {
        if let Some(bag) = self.bag.borrow_mut().as_mut() {
            f(bag);
        }
    }

    /// Writes the final path and the summary; the staging file's path.
    pub fn finish(&self) -> anyhow::Result<PathBuf> {
        let bag = self.bag.borrow_mut().take().context("run.mcap finished twice")?;
        let Bag {
            mut writer,
            ch,
            error,
            mut path,
            ..
        } = bag;
        if let Some(e) = error {
            let _ = std::fs::remove_file(&self.partial);
            return Err(e.context("writing run.mcap"));
        }
        let t = path.poses.last().map_or(0.0, |p| p.header.stamp.as_secs());
        path.header = Header::new(t, "map");
        writer.write(ch.path, t, &path)?;
        writer.finish()?;
        Ok(self.partial.clone())
    }
}

impl Controller for Recorder {
    fn on_imu(&mut self, imu: &ImuSample, dt_s: Option<f64>) {
        self.inner.on_imu(imu, dt_s);
        self.with_bag(|b| b.imu.push(*imu));
    }

    fn on_flow(&mut self, flow: &FlowSample, std_mps: f64) {
        self.inner.on_flow(flow, std_mps);
    }

    fn on_range_down(&mut self, range: &RangeSample) {
        self.inner.on_range_down(range);
        self.with_bag(|b| b.put(|c| c.range_down, range.stamp_s, &range_msg(range, "range_down")));
    }

    fn on_range_up(&mut self, range: &RangeSample) {
        self.inner.on_range_up(range);
        self.with_bag(|b| b.put(|c| c.range_up, range.stamp_s, &range_msg(range, "range_up")));
    }

    fn on_scan(&mut self, scan: &LidarScanSample) {
        self.inner.on_scan(scan);
        let s = &scan.scan;
        let n = s.ranges.len();
        let m = LaserScan {
            header: Header::new(scan.stamp_s, "base_link"),
            angle_min: s.angle_min_rad as f32,
            angle_max: (s.angle_min_rad + (n.max(1) - 1) as f64 * s.angle_increment_rad) as f32,
            angle_increment: s.angle_increment_rad as f32,
            time_increment: 0.0,
            scan_time: 0.0,
            range_min: s.range_min_m as f32,
            range_max: s.range_max_m as f32,
            ranges: s.ranges.iter().map(|r| *r as f32).collect(),
            intensities: Vec::new(),
        };
        self.with_bag(|b| b.put(|c| c.scan, scan.stamp_s, &m));
    }

    fn on_substep(&mut self, t_s: f64, plant: &Plant) {
        self.inner.on_substep(t_s, plant);
        let s = *plant.state();
        self.with_bag(|b| {
            let samples = std::mem::take(&mut b.imu);
            for imu in &samples {
                let m = Imu {
                    header: Header::new(imu.stamp_s, "base_link"),
                    orientation: quaternion_from_rpy(s.roll_rad, s.pitch_rad, s.yaw_rad),
                    angular_velocity: Vector3::from_array(imu.angular_velocity_body_rps),
                    linear_acceleration: Vector3::from_array(imu.specific_force_body_mps2),
                    ..Imu::default()
                };
                b.put(|c| c.imu, imu.stamp_s, &m);
            }
            b.imu = samples;
            b.imu.clear();
        });
    }

    fn estimate(&self) -> [f64; 6] {
        self.inner.estimate()
    }

    fn step(&mut self, input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        let out = self.inner.step(input, ctx);
        let s = *ctx.plant.state();
        let t = ctx.t_s;
        let c = out.command;
        let thrust = (c.thrust_mps2 / self.gravity_mps2 * self.hover_throttle).clamp(0.0, 1.0);
        let target = subt_onboard::AttitudeTarget {
            roll_rad: c.roll_rad,
            pitch_rad: c.pitch_rad,
            yaw_rad: s.yaw_rad + c.yaw_rate_rps * ctx.ts_s,
            yaw_rate_rps: c.yaw_rate_rps,
            thrust: if thrust.is_finite() {
                thrust
            } else {
                self.hover_throttle
            },
        };
        let measured = out.measured_m.map(|d| d.unwrap_or(f64::NAN));
        let d_s = self.d_s_m;
        self.with_bag(|b| {
            b.put(
                |c| c.attitude,
                t,
                &attitude_target_msg(&target, 3, Header::new(t, "base_link")),
            );
            let markers = obstacle_markers(&measured, d_s, &Header::new(t, "base_link"));
            b.put(|c| c.obstacles, t, &MarkerArray { markers });
            let pose = pose_of(&s);
            let tf = TfMessage {
                transforms: vec![TransformStamped {
                    header: Header::new(t, "map"),
                    child_frame_id: "base_link".into(),
                    transform: Transform {
                        translation: pose.position,
                        rotation: pose.orientation,
                    },
                }],
            };
            b.put(|c| c.tf, t, &tf);
            if t - b.last_path_pose_s >= 0.25 - 1e-9 {
                b.last_path_pose_s = t;
                b.path.poses.push(PoseStamped {
                    header: Header::new(t, "map"),
                    pose,
                });
            }
            if t - b.last_path_msg_s >= 1.0 - 1e-9 {
                b.last_path_msg_s = t;
                b.path.header = Header::new(t, "map");
                let path = b.path.clone();
                b.put(|c| c.path, t, &path);
            }
        });
        out
    }
}

/// Moves the finished bag into the run directory as `run.mcap`.
pub fn install(partial: &Path, out: &Path) -> anyhow::Result<PathBuf> {
    let dest = out.join(RUN_MCAP);
    std::fs::rename(partial, &dest).with_context(|| format!("moving the bag to {}", dest.display()))?;
    Ok(dest)
}
