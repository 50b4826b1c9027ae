//! OCP instance files (the anchors' `data/anchors/instances.json` format): `{"instances":
//! [{"id", "x0", "z_r", "vx_r", "vy_r", "u_prev", "d_s", ...}, ...]}`, one [`OcpParams`]
//! each (`x0` the paper's initial state x(0), `z_r`, `vx_r`, `vy_r` the references, `u_prev`
//! the last applied input, `d_s` the safety distance). The one parser of the workspace: `subt
//! solve` and `subt bench`, the anchor tests and the examples read instances with it. Parsing
//! only; the caller reads the file.

use serde_json::Value;

use crate::model::{NU, NX};
use crate::ocp::planes::{
    PlaneRow, PlaneRows, PlanesParams, SafetyRamp, FLOOR_NORMAL, K_MAX, NORMAL_TOLERANCE,
};
use crate::ocp::OcpParams;

/// One instance: its id, its category (when the file has one) and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Instance id, e.g. `043_b_tunnel`.
    pub id: String,
    /// Category, e.g. `b_tunnel` (the anchors' `category` field), when present.
    pub category: Option<String>,
    /// Parameters of the OCP.
    pub params: OcpParams,
}

/// What is wrong with an instances file; the message names the instance and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstanceError {
    /// The text is not JSON.
    #[error("not valid JSON: {0}")]
    Json(String),
    /// No top-level `instances` array.
    #[error("missing top-level array `instances`")]
    NoInstances,
    /// A field of one instance is missing or malformed.
    #[error("instance {instance}: {problem}")]
    Field {
        /// The instance: its id in backquotes, or `#k` (its index) when the id is unusable.
        instance: String,
        /// The field's name, e.g. `d_s`.
        field: String,
        /// What is wrong, naming the field.
        problem: String,
    },
}

fn field_error(id: &str, field: &str, problem: String) -> InstanceError {
    InstanceError::Field {
        instance: format!("`{id}`"),
        field: field.to_string(),
        problem,
    }
}

fn get<'a>(obj: &'a Value, id: &str, field: &str) -> Result<&'a Value, InstanceError> {
    obj.get(field)
        .ok_or_else(|| field_error(id, field, format!("missing field `{field}`")))
}

fn number(obj: &Value, id: &str, field: &str) -> Result<f64, InstanceError> {
    let v = get(obj, id, field)?;
    let x = v
        .as_f64()
        .ok_or_else(|| field_error(id, field, format!("field `{field}` must be a number, got {v}")))?;
    if !x.is_finite() {
        return Err(field_error(id, field, format!("field `{field}` is not finite")));
    }
    Ok(x)
}

fn array<const K: usize>(obj: &Value, id: &str, field: &str) -> Result<[f64; K], InstanceError> {
    let v = get(obj, id, field)?;
    let a = v
        .as_array()
        .ok_or_else(|| field_error(id, field, format!("field `{field}` must be an array")))?;
    if a.len() != K {
        let problem = format!("field `{field}` has {} numbers, expected {K}", a.len());
        return Err(field_error(id, field, problem));
    }
    let mut out = [0.0; K];
    for (i, e) in a.iter().enumerate() {
        out[i] = e.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
            field_error(
                id,
                field,
                format!("`{field}[{i}]` must be a finite number, got {e}"),
            )
        })?;
    }
    Ok(out)
}

/// Parses the JSON text of an instances file.
pub fn parse(text: &str) -> Result<Vec<Instance>, InstanceError> {
    let root: Value = serde_json::from_str(text).map_err(|e| InstanceError::Json(e.to_string()))?;
    let list = root
        .get("instances")
        .and_then(Value::as_array)
        .ok_or(InstanceError::NoInstances)?;
    let mut out = Vec::with_capacity(list.len());
    for (k, obj) in list.iter().enumerate() {
        let unnamed = |problem: String| InstanceError::Field {
            instance: format!("#{k}"),
            field: "id".to_string(),
            problem,
        };
        let id = match obj.get("id") {
            Some(Value::String(s)) => s.clone(),
            Some(other) => return Err(unnamed(format!("field `id` must be a string, got {other}"))),
            None => return Err(unnamed("missing field `id`".to_string())),
        };
        let params = OcpParams {
            x0: array::<NX>(obj, &id, "x0")?,
            z_ref_m: number(obj, &id, "z_r")?,
            vx_ref_mps: number(obj, &id, "vx_r")?,
            vy_ref_mps: number(obj, &id, "vy_r")?,
            u_prev: array::<NU>(obj, &id, "u_prev")?,
            safety_distance_m: number(obj, &id, "d_s")?,
        };
        let category = obj.get("category").and_then(Value::as_str).map(str::to_string);
        out.push(Instance { id, category, params });
    }
    Ok(out)
}

/// One instance of the K-plane OCP (`data/anchors_planes/instances.json`, docs/ocp_planes.md).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanesInstance {
    /// Instance id, e.g. `041_b_diag`.
    pub id: String,
    /// Category, e.g. `b_diag`, when present.
    pub category: Option<String>,
    /// Parameters of the OCP (planes in the file's order, then the floor).
    pub params: PlanesParams,
}

/// Parses the JSON text of a K-plane instances file: per instance `x0` (6: z, vx, vy, vz,
/// phi, theta), `z_r`, `vx_r`, `vy_r`, `u_prev`, `d_s`, `d_s_floor`, `planes` (list of
/// `{"normal": [3], "distance_m"}`, unit normals, not the floor's), `floor_m` (number or null);
/// at most `K_MAX` rows with the floor. Errors name the instance and the field.
pub fn parse_planes(text: &str) -> Result<Vec<PlanesInstance>, InstanceError> {
    let root: Value = serde_json::from_str(text).map_err(|e| InstanceError::Json(e.to_string()))?;
    let list = root
        .get("instances")
        .and_then(Value::as_array)
        .ok_or(InstanceError::NoInstances)?;
    let mut out = Vec::with_capacity(list.len());
    for (k, obj) in list.iter().enumerate() {
        let id = match obj.get("id") {
            Some(Value::String(s)) => s.clone(),
            _ => {
                return Err(InstanceError::Field {
                    instance: format!("#{k}"),
                    field: "id".to_string(),
                    problem: "missing or non-string field `id`".to_string(),
                })
            }
        };
        let d_s = number(obj, &id, "d_s")?;
        let d_s_floor = number(obj, &id, "d_s_floor")?;
        let mut rows = PlaneRows::new();
        let planes = get(obj, &id, "planes")?
            .as_array()
            .ok_or_else(|| field_error(&id, "planes", "field `planes` must be an array".to_string()))?;
        let floor = match get(obj, &id, "floor_m")? {
            Value::Null => None,
            _ => Some(number(obj, &id, "floor_m")?),
        };
        let n_rows = planes.len() + usize::from(floor.is_some());
        if n_rows > K_MAX {
            let problem = format!("field `planes`: at most {K_MAX} rows with the floor, got {n_rows}");
            return Err(field_error(&id, "planes", problem));
        }
        for (i, pl) in planes.iter().enumerate() {
            let name = format!("planes[{i}]");
            let normal = array::<3>(pl, &id, "normal")
                .map_err(|_| field_error(&id, &name, format!("`{name}.normal` must be 3 finite numbers")))?;
            let norm = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
            if (norm - 1.0).abs() > NORMAL_TOLERANCE || normal == FLOOR_NORMAL {
                let problem =
                    format!("`{name}.normal` must be a unit vector other than the floor's, |n| = {norm}");
                return Err(field_error(&id, &name, problem));
            }
            let distance_m = number(pl, &id, "distance_m").map_err(|_| {
                field_error(&id, &name, format!("`{name}.distance_m` must be a finite number"))
            })?;
            let mut row = PlaneRow::new(normal, distance_m, d_s);
            if let Some(ramp) = pl.get("recovery").filter(|v| !v.is_null()) {
                let bad = |f: &str| {
                    field_error(
                        &id,
                        &name,
                        format!("`{name}.recovery.{f}` must be a finite number"),
                    )
                };
                let start_m = number(ramp, &id, "start_m").map_err(|_| bad("start_m"))?;
                let rate_mps = number(ramp, &id, "rate_mps").map_err(|_| bad("rate_mps"))?;
                if rate_mps < 0.0 {
                    let problem = format!("`{name}.recovery.rate_mps` must be >= 0, got {rate_mps}");
                    return Err(field_error(&id, &name, problem));
                }
                row.ramp = SafetyRamp { start_m, rate_mps };
            }
            rows.push(row);
        }
        if let Some(d) = floor {
            rows.push(PlaneRow::new(FLOOR_NORMAL, d, d_s_floor));
        }
        let params = PlanesParams {
            x0: array::<6>(obj, &id, "x0")?,
            z_ref_m: number(obj, &id, "z_r")?,
            vx_ref_mps: number(obj, &id, "vx_r")?,
            vy_ref_mps: number(obj, &id, "vy_r")?,
            u_prev: array::<NU>(obj, &id, "u_prev")?,
            rows,
        };
        let category = obj.get("category").and_then(Value::as_str).map(str::to_string);
        out.push(PlanesInstance { id, category, params });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{"instances": [{"id": "a", "x0": [1,0,0,0,0,0,5,5,5,5,5],
        "z_r": 1, "vx_r": 0.5, "vy_r": 0, "u_prev": [0,0,9.8], "d_s": 1}]}"#;

    #[test]
    fn parses_a_good_file() {
        let v = parse(GOOD).unwrap();
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].params.vx_ref_mps, 0.5);
        assert_eq!(v[0].category, None);
    }

    #[test]
    fn errors_name_instance_and_field() {
        let e = parse(&GOOD.replace("\"d_s\": 1", "\"d_s\": \"one\"")).unwrap_err();
        assert!(
            e.to_string().contains("`a`") && e.to_string().contains("d_s"),
            "{e}"
        );
        assert!(
            matches!(&e, InstanceError::Field { field, .. } if field == "d_s"),
            "{e:?}"
        );
        let e = parse(&GOOD.replace("[1,0,0,0,0,0,5,5,5,5,5]", "[1,0,0,0,0,0,5,5,5,5]")).unwrap_err();
        assert!(
            e.to_string().contains("x0") && e.to_string().contains("10 numbers"),
            "{e}"
        );
        let e = parse(&GOOD.replace("\"x0\": [1,0,0,0,0,0,5,5,5,5,5],", "")).unwrap_err();
        assert_eq!(e.to_string(), "instance `a`: missing field `x0`");
        let e = parse(&GOOD.replace("\"id\": \"a\"", "\"id\": 3")).unwrap_err();
        assert_eq!(e.to_string(), "instance #0: field `id` must be a string, got 3");
        assert_eq!(parse("{}").unwrap_err(), InstanceError::NoInstances);
        assert!(parse("{").unwrap_err().to_string().starts_with("not valid JSON"));
    }

    const PLANES: &str = r#"{"instances": [{"id": "p", "x0": [1,0.5,0,0,0,0], "z_r": 1, "vx_r": 0.5,
        "vy_r": 0, "u_prev": [0,0,9.8], "d_s": 1, "d_s_floor": 0.5,
        "planes": [{"normal": [0.6, 0.8, 0], "distance_m": 2}], "floor_m": 0.9}]}"#;

    #[test]
    fn planes_file_parses_with_the_floor_last_and_errors_name_the_field() {
        let v = parse_planes(PLANES).unwrap();
        let rows = v[0].params.rows.as_slice();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            (rows[0].normal, rows[0].safety_distance_m),
            ([0.6, 0.8, 0.0], 1.0)
        );
        assert_eq!(
            (rows[1].normal, rows[1].distance_m, rows[1].safety_distance_m),
            (FLOOR_NORMAL, 0.9, 0.5)
        );
        let no_floor = parse_planes(&PLANES.replace("\"floor_m\": 0.9", "\"floor_m\": null")).unwrap();
        assert_eq!(no_floor[0].params.rows.len(), 1);
        let e = parse_planes(&PLANES.replace("[0.6, 0.8, 0]", "[0.6, 0.7, 0]")).unwrap_err();
        assert!(
            e.to_string().contains("`p`") && e.to_string().contains("planes[0].normal"),
            "{e}"
        );
        let e = parse_planes(&PLANES.replace("[0.6, 0.8, 0]", "[0, 0, -1]")).unwrap_err();
        assert!(e.to_string().contains("floor"), "{e}");
        let e = parse_planes(&PLANES.replace("\"d_s_floor\": 0.5,", "")).unwrap_err();
        assert_eq!(e.to_string(), "instance `p`: missing field `d_s_floor`");
        let many = format!(
            "[{}]",
            [r#"{"normal": [1,0,0], "distance_m": 3}"#; K_MAX].join(",")
        );
        let e = parse_planes(&PLANES.replace(r#"[{"normal": [0.6, 0.8, 0], "distance_m": 2}]"#, &many))
            .unwrap_err();
        assert!(e.to_string().contains("at most 12 rows"), "{e}");
        assert!(parse("{").unwrap_err().to_string().starts_with("not valid JSON"));
    }
}
