//! The node's outputs other than the setpoint, built from one `Onboard::step`
//! (`crates/subt-onboard/src/core.rs`): `diagnostic_msgs/DiagnosticArray` (solver status and
//! time, fallbacks, stale sensors) and `visualization_msgs/MarkerArray` (the five constraint
//! planes of the OCP at the measured distances, x+, x-, y+, y-, z+, and the safety distance
//! `d_s` as a disc), in base_link. The same builders feed `subt sim --mcap`.

use subt_onboard::{Counters, MissionPhase, OnboardStep, Sensor};

use crate::msg::{
    ColorRgba, DiagnosticArray, DiagnosticStatus, Header, KeyValue, Marker, Pose, Vector3, DIAG_ERROR,
    DIAG_OK, DIAG_WARN,
};

/// Marker `type` CUBE.
const CUBE: i32 = 1;
/// Marker `type` CYLINDER.
const CYLINDER: i32 = 3;
/// Marker `action` ADD.
const ADD: i32 = 0;
/// Marker `action` DELETE.
const DELETE: i32 = 2;

/// Unit normal (pointing away from the vehicle) of each constraint plane, x+, x-, y+, y-, z+.
const NORMALS: [[f64; 3]; 5] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// The obstacle markers: five planes at `distances_m` (x+, x-, y+, y-, z+; NaN: deleted),
/// red when closer than `d_s`, green otherwise, and a yellow disc of radius `d_s`.
pub fn obstacle_markers(distances_m: &[f64; 5], d_s_m: f64, header: &Header) -> Vec<Marker> {
    let mut out = Vec::with_capacity(6);
    for (i, (n, d)) in NORMALS.iter().zip(distances_m).enumerate() {
        let known = d.is_finite() && *d > 0.0;
        let d = if known { *d } else { 0.0 };
        let thin = 0.02;
        let scale = if n[2] != 0.0 {
            [2.0, 2.0, thin]
        } else if n[0] != 0.0 {
            [thin, 2.0, 1.0]
        } else {
            [2.0, thin, 1.0]
        };
        let close = d < d_s_m;
        out.push(Marker {
            header: header.clone(),
            ns: "subt_planes".into(),
            id: i as i32,
            r#type: CUBE,
            action: if known { ADD } else { DELETE },
            pose: Pose {
                position: Vector3::from_array([n[0] * d, n[1] * d, n[2] * d]),
                ..Pose::default()
            },
            scale: Vector3::from_array(scale),
            color: ColorRgba {
                r: if close { 1.0 } else { 0.1 },
                g: if close { 0.1 } else { 0.8 },
                b: 0.1,
                a: 0.5,
            },
            ..Marker::default()
        });
    }
    out.push(Marker {
        header: header.clone(),
        ns: "subt_safety_distance".into(),
        id: 0,
        r#type: CYLINDER,
        action: ADD,
        scale: Vector3::from_array([2.0 * d_s_m, 2.0 * d_s_m, 0.02]),
        color: ColorRgba {
            r: 1.0,
            g: 0.85,
            b: 0.0,
            a: 0.25,
        },
        ..Marker::default()
    });
    out
}

/// What the diagnostics report beyond the step itself.
#[derive(Debug, Clone, Copy)]
pub struct DiagContext<'a> {
    /// The core's counters.
    pub counters: Counters,
    /// The mission phase.
    pub phase: MissionPhase,
    /// The sensors that are not fresh now.
    pub stale: &'a [Sensor],
    /// Rejected samples per sensor, in `Sensor::ALL` order.
    pub rejected: [u64; 8],
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.into(),
        value: value.to_string(),
    }
}

/// `/subt/diagnostics`: `subt: navigator` (solver status and time, fallback, phase, counters)
/// and `subt: sensors` (stale sensors, rejected samples).
pub fn diagnostics(step: &OnboardStep, ctx: &DiagContext, header: Header) -> DiagnosticArray {
    let row = &step.row;
    let fallback = row.fallback;
    let solver_failed = matches!(
        fallback,
        "solver_error" | "non_finite_solution" | "non_finite_estimate"
    );
    let (level, message) = if solver_failed {
        (DIAG_ERROR, format!("fallback: {fallback}"))
    } else if let Some(s) = step.brake {
        (DIAG_WARN, format!("braking: {} stale", s.as_str()))
    } else {
        (DIAG_OK, format!("mission {}", ctx.phase.as_str()))
    };
    let navigator = DiagnosticStatus {
        level,
        name: "subt: navigator".into(),
        message,
        hardware_id: "subt".into(),
        values: vec![
            kv("mission_phase", ctx.phase.as_str()),
            kv("solver_status", row.solver_status),
            kv("solve_time_us", format!("{:.0}", row.solve_us)),
            kv("fallback", fallback),
            kv("fallbacks", ctx.counters.fallbacks),
            kv("stale_events", ctx.counters.stale_events),
            kv("overruns", ctx.counters.overruns),
            kv("thrust", format!("{:.4}", step.target.thrust)),
        ],
    };
    let stale: Vec<&str> = ctx.stale.iter().map(|s| s.as_str()).collect();
    let mut values = vec![kv("stale", stale.join(","))];
    for (s, n) in Sensor::ALL.iter().zip(ctx.rejected) {
        values.push(kv(&format!("rejected_{}", s.as_str()), n));
    }
    let sensors = DiagnosticStatus {
        level: if stale.is_empty() { DIAG_OK } else { DIAG_WARN },
        name: "subt: sensors".into(),
        message: if stale.is_empty() {
            "all fresh".into()
        } else {
            format!("stale: {}", stale.join(", "))
        },
        hardware_id: "subt".into(),
        values,
    };
    DiagnosticArray {
        header,
        status: vec![navigator, sensors],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_sit_at_the_distances_and_unknown_ones_are_deleted() {
        let h = Header::new(1.0, "base_link");
        let m = obstacle_markers(&[0.6, 2.0, f64::NAN, 1.5, 3.0], 1.0, &h);
        assert_eq!(m.len(), 6);
        assert_eq!(m[0].pose.position.x, 0.6);
        assert!(m[0].color.r > 0.9, "x+ inside d_s is red");
        assert_eq!(m[1].pose.position.x, -2.0);
        assert!(m[1].color.g > 0.5);
        assert_eq!(m[2].action, DELETE);
        assert_eq!(m[3].pose.position.y, -1.5);
        assert_eq!(m[4].pose.position.z, 3.0);
        assert_eq!(m[5].scale.x, 2.0);
    }
}
