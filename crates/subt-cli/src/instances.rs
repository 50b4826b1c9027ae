//! Reading OCP instance files (the anchors' `instances.json` format) with errors that name
//! the instance and the field.

use std::path::Path;

use anyhow::{anyhow, bail, Context};
use serde_json::Value;
use subt_core::model::{NU, NX};
use subt_core::ocp::OcpParams;

/// One instance: its id and its parameters.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Instance id, e.g. `043_b_tunnel`.
    pub id: String,
    /// Parameters of the OCP.
    pub params: OcpParams,
}

fn number(obj: &Value, id: &str, field: &str) -> anyhow::Result<f64> {
    let v = obj
        .get(field)
        .ok_or_else(|| anyhow!("instance `{id}`: missing field `{field}`"))?;
    let x = v
        .as_f64()
        .ok_or_else(|| anyhow!("instance `{id}`: field `{field}` must be a number, got {v}"))?;
    if !x.is_finite() {
        bail!("instance `{id}`: field `{field}` is not finite");
    }
    Ok(x)
}

fn array<const K: usize>(obj: &Value, id: &str, field: &str) -> anyhow::Result<[f64; K]> {
    let v = obj
        .get(field)
        .ok_or_else(|| anyhow!("instance `{id}`: missing field `{field}`"))?;
    let a = v
        .as_array()
        .ok_or_else(|| anyhow!("instance `{id}`: field `{field}` must be an array"))?;
    if a.len() != K {
        bail!(
            "instance `{id}`: field `{field}` has {} numbers, expected {K}",
            a.len()
        );
    }
    let mut out = [0.0; K];
    for (i, e) in a.iter().enumerate() {
        out[i] = e
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| anyhow!("instance `{id}`: `{field}[{i}]` must be a finite number, got {e}"))?;
    }
    Ok(out)
}

/// Parses the JSON text of an instances file: `{"instances": [{"id", "x0", "z_r", "vx_r",
/// "vy_r", "u_prev", "d_s", ...}, ...]}`.
pub fn parse(text: &str) -> anyhow::Result<Vec<Instance>> {
    let root: Value = serde_json::from_str(text).context("not valid JSON")?;
    let list = root
        .get("instances")
        .and_then(Value::as_array)
        .ok_or_else(|| anyhow!("missing top-level array `instances`"))?;
    let mut out = Vec::with_capacity(list.len());
    for (k, obj) in list.iter().enumerate() {
        let id = match obj.get("id") {
            Some(Value::String(s)) => s.clone(),
            Some(other) => bail!("instance #{k}: field `id` must be a string, got {other}"),
            None => bail!("instance #{k}: missing field `id`"),
        };
        let params = OcpParams {
            x0: array::<NX>(obj, &id, "x0")?,
            z_ref_m: number(obj, &id, "z_r")?,
            vx_ref_mps: number(obj, &id, "vx_r")?,
            vy_ref_mps: number(obj, &id, "vy_r")?,
            u_prev: array::<NU>(obj, &id, "u_prev")?,
            safety_distance_m: number(obj, &id, "d_s")?,
        };
        out.push(Instance { id, params });
    }
    Ok(out)
}

/// Reads and parses an instances file.
pub fn load(path: &Path) -> anyhow::Result<Vec<Instance>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse(&text).with_context(|| format!("in instances file {}", path.display()))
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
    }

    #[test]
    fn errors_name_instance_and_field() {
        let e = parse(&GOOD.replace("\"d_s\": 1", "\"d_s\": \"one\"")).unwrap_err();
        assert!(
            format!("{e:#}").contains("`a`") && format!("{e:#}").contains("d_s"),
            "{e:#}"
        );
        let e = parse(&GOOD.replace("[1,0,0,0,0,0,5,5,5,5,5]", "[1,0,0,0,0,0,5,5,5,5]")).unwrap_err();
        assert!(
            format!("{e:#}").contains("x0") && format!("{e:#}").contains("10 numbers"),
            "{e:#}"
        );
        let e = parse(&GOOD.replace("\"x0\": [1,0,0,0,0,0,5,5,5,5,5],", "")).unwrap_err();
        assert!(format!("{e:#}").contains("missing field `x0`"), "{e:#}");
    }
}
