//! The JSON-lines FAP protocol, one object per line:
//! `{"faps": {"open_jaw": 200, "19": 300}, "t": 1.25, "viseme": [1, 5, 40],
//!   "expression": [1, 63, 0, 0]}`.
//! FAPs by MPEG-4 name, BIFS alias, `fapN` or number; values in each FAP's FAPU; `t` in
//! seconds from the stream's start (optional); `viseme` = [select1, select2, blend] sets FAP 1,
//! `expression` = [select1, intensity1, select2, intensity2] sets FAP 2.

use super::frame::{Expression, FapFrame, Viseme};
use crate::mpeg4;

/// One decoded line: the frame (mask = the FAPs it carries) and its optional stream time.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonFrame {
    pub frame: FapFrame,
    pub t: Option<f64>,
}

/// Parses one line; the error says what is wrong, for an `error: …` reply.
pub fn decode_json_line(line: &str, number: i64) -> Result<JsonFrame, String> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let obj = value
        .as_object()
        .ok_or("expected a JSON object like {\"faps\": {\"open_jaw\": 200}}")?;
    if let Some(k) = obj
        .keys()
        .find(|k| !["faps", "t", "viseme", "expression"].contains(&k.as_str()))
    {
        return Err(format!(
            "unknown key {k:?} (expected faps, t, viseme, expression)"
        ));
    }
    let mut frame = FapFrame::new(number);
    if let Some(faps) = obj.get("faps") {
        let faps = faps
            .as_object()
            .ok_or("\"faps\" must be an object of name: value")?;
        for (name, v) in faps {
            let info = mpeg4::fap_by_name(name).ok_or_else(|| format!("unknown FAP {name:?}"))?;
            if info.number <= 2 {
                return Err(format!(
                    "FAP {name:?} takes several values: use \"viseme\" or \"expression\""
                ));
            }
            let x = v
                .as_f64()
                .ok_or_else(|| format!("FAP {name:?}: expected a number, found {v}"))?
                as f32;
            let bound = mpeg4::live_bound(info.number).unwrap_or(f32::INFINITY);
            if !x.is_finite() || x.abs() > bound {
                return Err(format!(
                    "FAP {name:?} = {v}: beyond ±{bound} (4 × the standard's coding range)"
                ));
            }
            frame.set_value(info.number, x);
        }
    }
    let numbers = |key: &str, n: usize| -> Result<Option<Vec<f32>>, String> {
        let Some(v) = obj.get(key) else {
            return Ok(None);
        };
        let a = v
            .as_array()
            .filter(|a| a.len() == n)
            .ok_or_else(|| format!("\"{key}\" must be an array of {n} numbers"))?;
        let x: Option<Vec<f32>> = a.iter().map(|e| e.as_f64().map(|f| f as f32)).collect();
        let x = x.ok_or_else(|| format!("\"{key}\" must be an array of {n} numbers"))?;
        // Selectors and 6-bit blends/intensities are small integers in the standard.
        if x.iter().any(|v| !(0.0..=63.0).contains(v)) {
            return Err(format!("\"{key}\" values must be within 0..=63"));
        }
        Ok(Some(x))
    };
    if let Some(v) = numbers("viseme", 3)? {
        frame.mask.set(1, true);
        frame.viseme = Some(Viseme {
            select1: v[0],
            select2: v[1],
            blend: v[2],
            def: 0.0,
        });
    }
    if let Some(e) = numbers("expression", 4)? {
        frame.mask.set(2, true);
        frame.expression = Some(Expression {
            select1: e[0],
            intensity1: e[1],
            select2: e[2],
            intensity2: e[3],
            init_face: 0.0,
            def: 0.0,
        });
    }
    let t = match obj.get("t") {
        None => None,
        Some(t) => match t.as_f64() {
            Some(x) if x.is_finite() && x >= 0.0 => Some(x),
            _ => {
                return Err(format!(
                    "\"t\" must be a non-negative number of seconds, found {t}"
                ));
            }
        },
    };
    Ok(JsonFrame { frame, t })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_numbers_and_aliases() {
        let f = decode_json_line(
            r#"{"faps": {"open_jaw": 200, "19": 300, "stretch_l_corner": -5}, "t": 1.25}"#,
            7,
        )
        .unwrap();
        assert_eq!(f.t, Some(1.25));
        assert_eq!(f.frame.number, 7);
        assert_eq!(f.frame.value(3), Some(200.0));
        assert_eq!(f.frame.value(19), Some(300.0));
        assert_eq!(f.frame.value(6), Some(-5.0));
        assert_eq!(f.frame.mask.count(), 3);
        let v =
            decode_json_line(r#"{"viseme": [1, 5, 40], "expression": [1, 63, 0, 0]}"#, 0).unwrap();
        assert!(v.frame.mask.is_set(1) && v.frame.mask.is_set(2));
        assert_eq!(v.frame.viseme.unwrap().blend, 40.0);
    }

    #[test]
    fn bad_lines_say_why() {
        for (line, want) in [
            ("{", "not JSON"),
            ("[1]", "expected a JSON object"),
            (r#"{"faps": {"smile": 1}}"#, "unknown FAP \"smile\""),
            (r#"{"faps": {"open_jaw": "a"}}"#, "expected a number"),
            (r#"{"faps": {"open_jaw": 1e30}}"#, "beyond"),
            (r#"{"fps": 3}"#, "unknown key \"fps\""),
            (r#"{"t": -1}"#, "\"t\" must be"),
            (r#"{"viseme": [1, 2]}"#, "array of 3"),
            (r#"{"faps": {"viseme": 2}}"#, "several values"),
        ] {
            let e = decode_json_line(line, 0).unwrap_err();
            assert!(e.contains(want), "{line}: {e}");
        }
    }
}
