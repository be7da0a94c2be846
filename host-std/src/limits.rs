//! The limits on every size that drives memory or time, checked before anything is
//! allocated, with messages that name the limit. Each is far above what the experiments
//! use and far below what would exhaust a laptop; the message says which limit refused.
//!
//! | limit | value | what it bounds |
//! |---|---|---|
//! | [`MAX_DP_STATES`] | 131,072 | states of a DP model (`grid solve`, `dp` agents and opponents): fields up to 16 x 16 |
//! | [`MAX_Q_VALUES`] | 16,777,216 | Q-table entries (states x actions) of a grid run or a loaded table |
//! | [`MAX_BENCH_SECONDS`] | 3,600 | `bench --seconds` |
//! | [`MAX_THREADS`] | 256 | `--jobs` and `--threads` of every command |
//!
//! The Pen Football recording limits ([`crate::pen::play::MAX_RECORD_TICKS`] ticks,
//! [`crate::pen::trajectory::MAX_NAME`] bytes per agent name) live with the format, and the
//! Python `VecEnv`'s (`MAX_COPIES` copies, `MAX_VALUES` observation values, `MAX_ENV_BYTES`,
//! `MAX_THREADS` worker threads) with it in `host-py/src/vec.rs`.

use anyhow::{Result, bail};

/// The most states a DP model may have: `(rows x cols)^2 x 2` is 131,072 on a 16 x 16 field.
/// The model stores up to 100 transitions of 8 bytes per state (20 per state-action pair),
/// so the limit keeps it near 110 MB; the paper's 6 x 8 field has 4,608 states.
pub const MAX_DP_STATES: u64 = 131_072;

/// The most entries (states x actions, 4 bytes each: 64 MB) a Q-table may have. The paper's
/// tables have 4,800 (relative) and 18,432 (absolute).
pub const MAX_Q_VALUES: u64 = 1 << 24;

/// The longest `bench --seconds`: one hour per measurement.
pub const MAX_BENCH_SECONDS: f64 = 3_600.0;

/// The most worker threads a command starts (`--jobs`, `--threads`).
pub const MAX_THREADS: u64 = 256;

/// Refuses a DP model of `states` states for a `rows` x `cols` field.
pub fn dp_states(states: u64, rows: u8, cols: u8) -> Result<()> {
    if states > MAX_DP_STATES {
        bail!(
            "the DP agent for a {rows} x {cols} field needs {states} states (a model of about {} MB); the limit is {MAX_DP_STATES} states (MAX_DP_STATES: fields up to 16 x 16)",
            states.saturating_mul(100 * 8) >> 20
        );
    }
    Ok(())
}

/// Refuses a Q-table of `states` x `actions` entries.
pub fn q_values(states: u64, actions: u64) -> Result<()> {
    let n = states.saturating_mul(actions);
    if n > MAX_Q_VALUES {
        bail!(
            "the Q-table would have {states} states x {actions} actions = {n} entries ({} MB); the limit is {MAX_Q_VALUES} entries (MAX_Q_VALUES); use a smaller field or the relative encoding",
            n.saturating_mul(4) >> 20
        );
    }
    Ok(())
}

/// Reads `path` as a JSON object into `T` (`what` names the kind of file in errors): an
/// array or a scalar is refused rather than read positionally into the fields.
pub fn json_object<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    what: &str,
) -> Result<T> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    json_object_text(&text, &path.display().to_string(), what)
}

/// [`json_object`] of a text; `name` (the file) is used in errors.
pub fn json_object_text<T: serde::de::DeserializeOwned>(
    text: &str,
    name: &str,
    what: &str,
) -> Result<T> {
    let invalid = |e: serde_json::Error| {
        anyhow::anyhow!(
            "{name} is not a valid {what}: {}",
            clip_quoted(&e.to_string())
        )
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(invalid)?;
    if !value.is_object() {
        let kind = match value {
            serde_json::Value::Array(_) => "an array",
            serde_json::Value::String(_) => "a string",
            serde_json::Value::Number(_) => "a number",
            serde_json::Value::Bool(_) => "a boolean",
            _ => "null",
        };
        bail!(
            "{name} is not a valid {what}: it holds {kind}; a configuration is a JSON object of named fields, e.g. {{\"games\": 1000}}"
        );
    }
    // Decoded from the text again (not from `value`), so that errors keep their line and
    // column, from which the key is named (serde's type errors name the type, not the key).
    serde_json::from_str(text).map_err(|e| {
        let msg = e.to_string();
        let refused_value = ["invalid type", "invalid value", "invalid length"]
            .iter()
            .any(|p| msg.starts_with(p));
        match key_before(text, e.line(), e.column()).filter(|_| refused_value) {
            Some(k) => anyhow::anyhow!(
                "{name} is not a valid {what}: the value of {:?} is refused: {}",
                crate::clip(&k),
                clip_quoted(&msg)
            ),
            None => invalid(e),
        }
    })
}

/// The last object key (`"key":`) that starts before 1-based `line` and `column` of `text`:
/// the key whose value a decoding error at that place refused. A small scanner of JSON's
/// strings (escapes included), so that a quote or colon inside a string is not read as one.
fn key_before(text: &str, line: usize, column: usize) -> Option<String> {
    let start = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>();
    let end = (start + column).min(text.len());
    let bytes = &text.as_bytes()[..end];
    let (mut i, mut last_string, mut key) = (0, None, None);
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                let open = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                last_string = text.get(open..i.min(bytes.len())).map(str::to_string);
            }
            b':' => key = last_string.take().or(key),
            b' ' | b'\t' | b'\r' | b'\n' => {}
            _ => last_string = None,
        }
        i += 1;
    }
    key
}

/// `message` with every `` `quoted` `` part (how serde quotes a key or a value it refuses)
/// clipped to 64 characters and its byte count ([`crate::clip`]): a 50 MB name in a JSON
/// file gives a short message.
pub fn clip_quoted(message: &str) -> String {
    message
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            if i % 2 == 1 {
                crate::clip(part)
            } else {
                part.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_refuse_above_and_accept_at_the_limit() {
        assert!(dp_states(MAX_DP_STATES, 16, 16).is_ok());
        let e = dp_states(2 * 10_000 * 10_000, 100, 100)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("MAX_DP_STATES") && e.contains("100 x 100"),
            "{e}"
        );
        assert!(q_values(MAX_Q_VALUES / 4, 4).is_ok());
        let e = q_values(u64::MAX, 4).unwrap_err().to_string();
        assert!(e.contains("MAX_Q_VALUES"), "{e}");
    }

    #[test]
    fn a_configuration_must_be_a_json_object() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct C {
            a: Option<String>,
            b: Option<u32>,
        }
        let d = std::env::temp_dir().join(format!("soccerlab-limits-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("c.json");
        for (text, kind) in [
            ("[]", "an array"),
            ("[\"gss\", 10]", "an array"),
            ("7", "a number"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = json_object::<C>(&p, "thing").unwrap_err().to_string();
            assert!(e.contains(kind) && e.contains("JSON object"), "{text}: {e}");
        }
        let long = format!("{{\"{}\": 1}}", "k".repeat(1_000_000));
        std::fs::write(&p, long).unwrap();
        let e = json_object::<C>(&p, "thing").unwrap_err().to_string();
        assert!(e.len() < 400 && e.contains("(1000000 bytes)"), "{e}");
        std::fs::write(&p, "{\"b\": 3}").unwrap();
        assert_eq!(json_object::<C>(&p, "thing").unwrap().b, Some(3));
        // A refused value is named by its key, also after strings holding quotes and colons.
        for (text, key) in [
            ("{\"b\": \"many\"}", "\"b\""),
            ("{\"a\": \"x:\\\"y\\\":\",\n  \"b\": -1}", "\"b\""),
            ("{\"a\": 5}", "\"a\""),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = json_object::<C>(&p, "thing").unwrap_err().to_string();
            assert!(
                e.contains(&format!("the value of {key} is refused")),
                "{text}: {e}"
            );
        }
        std::fs::write(&p, "{\"c\": 1}").unwrap();
        let e = json_object::<C>(&p, "thing").unwrap_err().to_string();
        assert!(
            e.contains("unknown field") && !e.contains("the value of"),
            "{e}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
